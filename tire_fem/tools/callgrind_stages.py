#!/usr/bin/env python3
"""Instructions per macro step and stage of `tire_bench` from callgrind (session 6).

The AVX2 build inlines the whole step into `Tire::advance_avx2`, so callgrind's
function costs no longer separate the stages. Instead every instruction address is
assigned to the innermost stage function of its inlining chain (`llvm-addr2line -i`).

  valgrind --tool=callgrind --dump-instr=yes --compress-pos=no --compress-strings=no \\
      --toggle-collect=tire_fem::tire::Tire::advance \\
      --toggle-collect=tire_fem::tire::Tire::advance_avx2 \\
      --callgrind-out-file=run.N.out <target>/release/tire_bench N 100x7      (N = 100, 300)
  python3 callgrind_stages.py <target>/release/tire_bench run.100.out run.300.out

prints (run.300 − run.100)/200 per stage, i.e. per step after the warm-up
(`TIRE_ISA=baseline` in the environment of the valgrind runs measures the SSE2 build).
"""
import collections
import re
import subprocess
import sys

RULES = [
    ("contact", ("eval_contact",)),
    ("solve: FFT", ("Fft::",)),
    ("solve: rest (rotation, packing, block mat-vecs)", ("Circulant::solve_in_place", "Factor::solve", "symv2")),
    ("frame forces + rhs", ("frame_forces_rhs",)),
    ("output mapping", ("compute_outputs", "spread_cell", "clear_box")),
]
REST = "rest (Newmark passes, acceptance, commit, backup)"
LIBC = "libc (memset/memcpy of the force vectors)"


def parse(path):
    """Self cost per (object, address) of the first event (Ir)."""
    cost = collections.Counter()
    obj, skip, objs, npos = None, False, {}, 1
    for line in open(path):
        line = line.rstrip("\n")
        if not line:
            continue
        if line.startswith("positions:"):
            npos = len(line.split()) - 1
        elif line.startswith("ob="):
            m = re.match(r"ob=\((\d+)\)(?: (.*))?", line)
            if m:
                if m.group(2):
                    objs[m.group(1)] = m.group(2)
                obj = objs.get(m.group(1))
            else:
                obj = line[3:]
        elif line.startswith("calls="):
            skip = True  # the next cost line is the inclusive cost of the call
        elif line[0].isdigit() or line.startswith("0x"):
            parts = line.split()
            if skip:
                skip = False
                continue
            addr = int(parts[0], 16) if parts[0].startswith("0x") else int(parts[0])
            if len(parts) > npos:
                cost[(obj, addr)] += int(parts[npos])
    return cost


def main():
    binary, f100, f300 = sys.argv[1:4]
    name = binary.split("/")[-1]
    c100, c300 = parse(f100), parse(f300)
    addrs = sorted({a for (o, a) in list(c100) + list(c300) if o and o.endswith(name)})
    out = subprocess.run(
        ["llvm-addr2line", "-a", "-i", "-f", "-C", "-e", binary],
        input="\n".join(hex(a) for a in addrs) + "\n",
        capture_output=True,
        text=True,
    ).stdout
    frames, cur = {}, None
    for ln in out.split("\n"):
        if ln.startswith("0x") and ":" not in ln:
            cur = int(ln, 16)
            frames[cur] = []
        elif ln and cur is not None:
            frames[cur].append(ln)
    stage = {}
    for a in addrs:
        st = REST
        for f in frames.get(a, [])[0::2]:  # function names, innermost first
            hit = next((n for n, keys in RULES if any(k in f for k in keys)), None)
            if hit:
                st = hit
                break
        stage[a] = st
    tot = collections.Counter()
    for cst, sign in ((c300, 1), (c100, -1)):
        for (o, a), v in cst.items():
            s = stage.get(a, REST) if (o and o.endswith(name)) else LIBC
            tot[s] += sign * v
    total = sum(tot.values())
    for s, v in sorted(tot.items(), key=lambda x: -x[1]):
        print(f"{s:52s} {v / 200 / 1000:8.1f} k  {100 * v / total:5.1f} %")
    print(f"{'total':52s} {total / 200 / 1000:8.1f} k")


if __name__ == "__main__":
    main()
