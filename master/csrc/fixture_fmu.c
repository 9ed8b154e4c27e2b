/* Test fixture for the master's own tests: an oscillator mass as an FMI 2.0 and FMI 3.0
 * co-simulation binary (both symbol sets in one library).
 *   m x'' = -k x - kc (x - x_in) + F_in + sum(f_in[0..3])
 * integrated EXACTLY over each step for inputs that are polynomials of degree <= 2 in
 * time (FMI 2 input derivatives), so a coupled run measures coupling error only.
 * Outputs: x, v, Fc = kc (x - x_in), field[3] = Fc * (0.2, 0.3, 0.5).
 * Failure injection: doStep returns Error once t+h > fail_time, Discard when h > discard_h.
 * Compiled with -DOMIT_DOSTEP it lacks fmi2DoStep/fmi3DoStep (missing-symbol test). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdbool.h>
#include <stddef.h>

typedef struct {
    double t, m, k, kc, x0, v0, x, v;
    double F[3], X[3];      /* input value, 1st, 2nd derivative: F_in, x_in */
    double f[3];            /* f_in array */
    double fail_time, discard_h;
} S;

typedef void (*log3_t)(void *, int, const char *, const char *);
typedef void (*log2_t)(void *, const char *, int, const char *, const char *, ...);
typedef struct { log2_t logger; void *(*alloc)(size_t, size_t); void (*freef)(void *); void *step_finished; void *env; } cb2_t;

typedef struct {
    S s;
    int version;
    log3_t log3; void *env3;
    cb2_t cb2; char name[64];
} Inst;

static void logmsg(Inst *in, int status, const char *msg) {
    if (in->version == 3 && in->log3) in->log3(in->env3, status, "fixture", msg);
    if (in->version == 2 && in->cb2.logger) in->cb2.logger(in->cb2.env, in->name, status, "fixture", "%s (t=%g)", msg, in->s.t);
}

static void init_state(S *s) {
    memset(s, 0, sizeof *s);
    s->m = 1.0; s->fail_time = 1e300; s->discard_h = 1e300;
}

static double fc(const S *s) { return s->kc * (s->x - s->X[0]); }

static double get1(S *s, unsigned vr, int idx) {
    switch (vr) {
    case 0: return s->t;
    case 1: return s->m; case 2: return s->k; case 3: return s->kc;
    case 4: return s->x0; case 5: return s->v0;
    case 6: return s->F[0]; case 7: return s->X[0];
    case 8: return s->x; case 9: return s->v; case 10: return fc(s);
    case 11: return s->fail_time; case 12: return s->discard_h;
    case 14: { static const double w[3] = {0.2, 0.3, 0.5}; return fc(s) * w[idx]; }
    case 15: return fc(s) * 0.3; case 16: return fc(s) * 0.5;
    case 17: return s->f[idx]; case 18: return s->f[1]; case 19: return s->f[2];
    default: return NAN;
    }
}

static int set1(S *s, unsigned vr, int idx, double v) {
    switch (vr) {
    case 1: s->m = v; return 0; case 2: s->k = v; return 0; case 3: s->kc = v; return 0;
    case 4: s->x0 = v; s->x = v; return 0; case 5: s->v0 = v; s->v = v; return 0;
    case 6: s->F[0] = v; return 0; case 7: s->X[0] = v; return 0;
    case 11: s->fail_time = v; return 0; case 12: s->discard_h = v; return 0;
    case 17: s->f[idx] = v; return 0; case 18: s->f[1] = v; return 0; case 19: s->f[2] = v; return 0;
    default: return -1;
    }
}

/* 0 ok, 2 discard, 3 error */
static int step(Inst *in, double t, double h) {
    S *s = &in->s;
    if (!(h > 0) || !isfinite(h)) { logmsg(in, 3, "invalid step size"); return 3; }
    if (t + h > s->fail_time + 1e-12) { logmsg(in, 3, "injected failure: fail_time reached"); return 3; }
    if (h > s->discard_h) { logmsg(in, 2, "step too large, discarding"); return 2; }
    double m = s->m, fsum = s->f[0] + s->f[1] + s->f[2];
    double a0 = (s->kc * s->X[0] + s->F[0] + fsum) / m;
    double a1 = (s->kc * s->X[1] + s->F[1]) / m;
    double a2 = (s->kc * s->X[2] + s->F[2]) / (2.0 * m);
    double w2 = (s->k + s->kc) / m;
    double x = s->x, v = s->v, xn, vn;
    if (w2 > 0) {
        double w = sqrt(w2), C = a2 / w2, B = a1 / w2, A = (a0 - 2.0 * C) / w2;
        double y0 = x - A, y1 = v - B, c = cos(w * h), sn = sin(w * h);
        xn = y0 * c + y1 / w * sn + A + B * h + C * h * h;
        vn = -y0 * w * sn + y1 * c + B + 2.0 * C * h;
    } else {
        xn = x + v * h + a0 * h * h / 2 + a1 * h * h * h / 6 + a2 * h * h * h * h / 12;
        vn = v + a0 * h + a1 * h * h / 2 + a2 * h * h * h / 3;
    }
    s->x = xn; s->v = vn; s->t = t + h;
    /* inputs advance along their polynomial to the end of the step */
    s->F[0] += s->F[1] * h + 0.5 * s->F[2] * h * h; s->F[1] += s->F[2] * h;
    s->X[0] += s->X[1] * h + 0.5 * s->X[2] * h * h; s->X[1] += s->X[2] * h;
    return 0;
}

/* ---------------- FMI 3.0 ---------------- */
void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *res, bool vis, bool log,
                                  bool ev, bool early, const unsigned *req, size_t nreq, void *env, log3_t lm, void *iu) {
    (void)token; (void)res; (void)vis; (void)log; (void)ev; (void)early; (void)req; (void)nreq; (void)iu;
    Inst *in = calloc(1, sizeof *in);
    if (!in) return NULL;
    in->version = 3; in->log3 = lm; in->env3 = env;
    snprintf(in->name, sizeof in->name, "%s", name ? name : "");
    init_state(&in->s);
    return in;
}
void fmi3FreeInstance(void *p) { free(p); }
int fmi3EnterInitializationMode(void *p, bool td, double tol, double t0, bool sd, double t1) {
    (void)td; (void)tol; (void)sd; (void)t1; ((Inst *)p)->s.t = t0; return 0; }
int fmi3ExitInitializationMode(void *p) { (void)p; return 0; }
int fmi3Terminate(void *p) { (void)p; return 0; }
#ifndef OMIT_DOSTEP
int fmi3DoStep(void *p, double t, double h, bool nsp, bool *ev, bool *term, bool *early, double *last) {
    (void)nsp; Inst *in = p; *ev = false; *term = false; *early = false;
    int r = step(in, t, h); *last = in->s.t; return r; }
#endif
static int nvals3(unsigned vr) { return (vr == 14 || vr == 17) ? 3 : 1; }
int fmi3GetFloat64(void *p, const unsigned *vr, size_t n, double *v, size_t nv) {
    Inst *in = p; size_t k = 0;
    for (size_t i = 0; i < n; i++) for (int j = 0; j < nvals3(vr[i]); j++) {
        if (k >= nv) { logmsg(in, 3, "fmi3GetFloat64: nValues too small"); return 3; }
        v[k++] = get1(&in->s, vr[i], j); }
    if (k != nv) { logmsg(in, 3, "fmi3GetFloat64: nValues mismatch"); return 3; }
    return 0; }
int fmi3SetFloat64(void *p, const unsigned *vr, size_t n, const double *v, size_t nv) {
    Inst *in = p; size_t k = 0;
    for (size_t i = 0; i < n; i++) for (int j = 0; j < nvals3(vr[i]); j++) {
        if (k >= nv || set1(&in->s, vr[i], j, v[k++]) != 0) { logmsg(in, 3, "fmi3SetFloat64: bad reference or size"); return 3; } }
    return k == nv ? 0 : 3; }
int fmi3GetInt32(void *p, const unsigned *vr, size_t n, int *v, size_t nv) { (void)p; (void)vr; (void)n; (void)v; (void)nv; return 3; }
int fmi3SetInt32(void *p, const unsigned *vr, size_t n, const int *v, size_t nv) { (void)p; (void)vr; (void)n; (void)v; (void)nv; return 3; }
int fmi3GetUInt64(void *p, const unsigned *vr, size_t n, unsigned long long *v, size_t nv) { (void)p; (void)vr; (void)n; (void)v; (void)nv; return 3; }
int fmi3SetUInt64(void *p, const unsigned *vr, size_t n, const unsigned long long *v, size_t nv) { (void)p; (void)vr; (void)n; (void)v; (void)nv; return 3; }
int fmi3GetBoolean(void *p, const unsigned *vr, size_t n, bool *v, size_t nv) { (void)p; (void)vr; (void)n; (void)v; (void)nv; return 3; }
int fmi3SetBoolean(void *p, const unsigned *vr, size_t n, const bool *v, size_t nv) { (void)p; (void)vr; (void)n; (void)v; (void)nv; return 3; }
int fmi3SetString(void *p, const unsigned *vr, size_t n, const char *const *v, size_t nv) { (void)p; (void)vr; (void)n; (void)v; (void)nv; return 3; }
static int get_state(void *p, void **st) {
    if (!*st) { *st = malloc(sizeof(S)); if (!*st) return 3; }
    memcpy(*st, &((Inst *)p)->s, sizeof(S)); return 0; }
static int set_state(void *p, void *st) { if (!st) return 3; memcpy(&((Inst *)p)->s, st, sizeof(S)); return 0; }
static int free_state(void *p, void **st) { (void)p; if (st && *st) { free(*st); *st = NULL; } return 0; }
static int ser_size(void *p, void *st, size_t *n) { (void)p; (void)st; *n = sizeof(S); return 0; }
static int ser(void *p, void *st, unsigned char *b, size_t n) { (void)p; if (n != sizeof(S)) return 3; memcpy(b, st, n); return 0; }
static int deser(void *p, const unsigned char *b, size_t n, void **st) {
    (void)p; if (n != sizeof(S)) return 3; *st = malloc(n); if (!*st) return 3; memcpy(*st, b, n); return 0; }
int fmi3GetFMUState(void *p, void **st) { return get_state(p, st); }
int fmi3SetFMUState(void *p, void *st) { return set_state(p, st); }
int fmi3FreeFMUState(void *p, void **st) { return free_state(p, st); }
int fmi3SerializedFMUStateSize(void *p, void *st, size_t *n) { return ser_size(p, st, n); }
int fmi3SerializeFMUState(void *p, void *st, unsigned char *b, size_t n) { return ser(p, st, b, n); }
int fmi3DeserializeFMUState(void *p, const unsigned char *b, size_t n, void **st) { return deser(p, b, n, st); }

/* ---------------- FMI 2.0 ---------------- */
void *fmi2Instantiate(const char *name, int type, const char *guid, const char *res, const cb2_t *cb, int vis, int log) {
    (void)guid; (void)res; (void)vis; (void)log;
    if (type != 1 || !cb) return NULL;
    Inst *in = calloc(1, sizeof *in);
    if (!in) return NULL;
    in->version = 2; in->cb2 = *cb;
    snprintf(in->name, sizeof in->name, "%s", name ? name : "");
    init_state(&in->s);
    return in;
}
void fmi2FreeInstance(void *p) { free(p); }
int fmi2SetupExperiment(void *p, int td, double tol, double t0, int sd, double t1) {
    (void)td; (void)tol; (void)sd; (void)t1; ((Inst *)p)->s.t = t0; return 0; }
int fmi2EnterInitializationMode(void *p) { (void)p; return 0; }
int fmi2ExitInitializationMode(void *p) { (void)p; return 0; }
int fmi2Terminate(void *p) { (void)p; return 0; }
#ifndef OMIT_DOSTEP
int fmi2DoStep(void *p, double t, double h, int nsp) { (void)nsp; return step(p, t, h); }
#endif
int fmi2GetReal(void *p, const unsigned *vr, size_t n, double *v) {
    Inst *in = p;
    for (size_t i = 0; i < n; i++) { v[i] = get1(&in->s, vr[i], vr[i] == 14 ? 0 : vr[i] == 17 ? 0 : 0);
        if (vr[i] > 19) { logmsg(in, 3, "fmi2GetReal: unknown value reference"); return 3; } }
    return 0; }
int fmi2SetReal(void *p, const unsigned *vr, size_t n, const double *v) {
    Inst *in = p;
    for (size_t i = 0; i < n; i++) if (set1(&in->s, vr[i], 0, v[i]) != 0) { logmsg(in, 3, "fmi2SetReal: not settable"); return 3; }
    return 0; }
int fmi2SetRealInputDerivatives(void *p, const unsigned *vr, size_t n, const int *ord, const double *v) {
    Inst *in = p;
    for (size_t i = 0; i < n; i++) {
        if (ord[i] < 1 || ord[i] > 2) { logmsg(in, 3, "unsupported derivative order"); return 3; }
        if (vr[i] == 6) in->s.F[ord[i]] = v[i];
        else if (vr[i] == 7) in->s.X[ord[i]] = v[i];
        else { logmsg(in, 3, "input derivative of a non-interpolated input"); return 3; }
    }
    return 0; }
int fmi2GetInteger(void *p, const unsigned *vr, size_t n, int *v) { (void)p; (void)vr; (void)n; (void)v; return 3; }
int fmi2SetInteger(void *p, const unsigned *vr, size_t n, const int *v) { (void)p; (void)vr; (void)n; (void)v; return 3; }
int fmi2GetBoolean(void *p, const unsigned *vr, size_t n, int *v) { (void)p; (void)vr; (void)n; (void)v; return 3; }
int fmi2SetBoolean(void *p, const unsigned *vr, size_t n, const int *v) { (void)p; (void)vr; (void)n; (void)v; return 3; }
int fmi2SetString(void *p, const unsigned *vr, size_t n, const char *const *v) { (void)p; (void)vr; (void)n; (void)v; return 3; }
int fmi2GetFMUstate(void *p, void **st) { return get_state(p, st); }
int fmi2SetFMUstate(void *p, void *st) { return set_state(p, st); }
int fmi2FreeFMUstate(void *p, void **st) { return free_state(p, st); }
int fmi2SerializedFMUstateSize(void *p, void *st, size_t *n) { return ser_size(p, st, n); }
int fmi2SerializeFMUstate(void *p, void *st, unsigned char *b, size_t n) { return ser(p, st, b, n); }
int fmi2DeSerializeFMUstate(void *p, const unsigned char *b, size_t n, void **st) { return deser(p, b, n, st); }

/* remaining FMI 2.0 common + co-simulation functions (the standard requires all of them) */
const char *fmi2GetTypesPlatform(void) { return "default"; }
const char *fmi2GetVersion(void) { return "2.0"; }
int fmi2SetDebugLogging(void *p, int on, size_t n, const char *const *c) { (void)p; (void)on; (void)n; (void)c; return 0; }
int fmi2Reset(void *p) { Inst *in = p; double t = in->s.t; init_state(&in->s); in->s.t = t; return 0; }
int fmi2GetString(void *p, const unsigned *vr, size_t n, const char **v) { (void)p; (void)vr; (void)n; (void)v; return 3; }
int fmi2GetDirectionalDerivative(void *p, const unsigned *a, size_t na, const unsigned *b, size_t nb, const double *dv, double *out) {
    (void)p; (void)a; (void)na; (void)b; (void)nb; (void)dv; (void)out; return 3; }
int fmi2GetRealOutputDerivatives(void *p, const unsigned *vr, size_t n, const int *ord, double *v) { (void)p; (void)vr; (void)n; (void)ord; (void)v; return 3; }
int fmi2CancelStep(void *p) { (void)p; return 3; }
int fmi2GetStatus(void *p, int k, int *v) { (void)p; (void)k; (void)v; return 2; }
int fmi2GetRealStatus(void *p, int k, double *v) { Inst *in = p; if (k == 2) { *v = in->s.t; return 0; } return 2; }
int fmi2GetIntegerStatus(void *p, int k, int *v) { (void)p; (void)k; (void)v; return 2; }
int fmi2GetBooleanStatus(void *p, int k, int *v) { (void)p; (void)k; (void)v; return 2; }
int fmi2GetStringStatus(void *p, int k, const char **v) { (void)p; (void)k; (void)v; return 2; }
