#!/bin/bash
# Alternated thread-CPU benchmark of tire_bench builds (session 6 quiet window).
# usage: ab.sh <n_free> <n_locked> <steps> <out> NAME=BINARY[:baseline] ...
#   e.g. ab.sh 12 6 3000 ab.txt A=/tmp/A/tire_bench B-sse2=target/release/tire_bench:baseline \
#        B-avx2=target/release/tire_bench
# Each line of <out>: row, alternation, name, CPU µs per step (tire_bench column 5);
# load average and the cpu line of /proc/stat (steal = 8th number) before and after.
NF=$1; NL=$2; STEPS=$3; OUT=$4; shift 4
stat() { echo "# $(date -u +%H:%M:%S) $(uptime | sed 's/.*load average/load average/')"; echo "# $(grep '^cpu ' /proc/stat)"; }
{
stat
for row in 100x7 100x7L; do
  n=$NF; [ "$row" = 100x7L ] && n=$NL
  for i in $(seq 1 "$n"); do
    for spec in "$@"; do
      name=${spec%%=*}; bin=${spec#*=}; isa=avx2
      case $bin in *:baseline) bin=${bin%:baseline}; isa=baseline;; esac
      r=$(TIRE_ISA=$isa "$bin" "$STEPS" "$row" | awk -v r="$row" '$1==r {print $5}')
      echo "$row $i $name $r"
    done
  done
  stat
done
} >> "$OUT" 2>&1
