/*
 * The benchmark's 6-DOF mission in plain C99: REMUS 100 through the SIMremus100 waypoints (remus-waypoints),
 * for a side-by-side measure of native speed of auvsim's whole closed loop.
 *
 * One RK4 loop at a fixed step over: the 6-DOF model (M nu_r' + C(nu_r) nu_r - F_h(nu_r) + g(eta) = tau,
 * coefficient-times-monomial hydrodynamics, a constant current), the vehicle's fins and propeller (lag,
 * rate and angle limits, each allocated its row by inverting its own model at the current speed), and the
 * path-following law (LOS / ILOS / ALOS on straight legs, the along-track switching rule, surge PI,
 * heading PID or sliding mode behind a 2nd-order reference filter, depth through a lagged, rate-limited
 * pitch reference, conditional-integration anti-windup on the actuators' settled shortfall), with the
 * law's states integrated with the vehicle's.  Every record_every-th step is stored in a preallocated
 * array of the same width as auvsim's records; the divergence envelope is checked after every step and
 * the run ends when the last waypoint is reached.  It is the algorithm of auvsim's kernels written out
 * directly for this case (fins and a propeller; no thrusters; forces allocated, not direct commands).
 *
 * Usage: mission CASE_FILE.  The file (bench/run.py writes it) holds whitespace-separated numbers:
 *   the layout: 38 offsets (see read_layout), then MAX_PITCH, the saturation threshold, MIN_FIN_SPEED;
 *   n_p p[n_p]   the model block      n_q q[n_q]   the law block     n_pa pa[n_pa]  the actuators' block
 *   n_ia ia[n_ia]  the actuators' ints (auvsim.simulation.six_dof)   Vc[3]   n_x x0[n_x]
 *   dt steps record_every limits[12]
 * Prints: steps=N seconds=S x=X y=Y status=S leg=K  (seconds: the integration loop only).
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define PI 3.14159265358979323846
#define NS 28 /* N_STATE6 */

static int TS, MF, FIN, PROP, F_T, F_MAX, F_RATE, F_FORCE, F_PRIMARY, P_T, P_MAX, P_KT, P_KQ, P_KTU, P_KQU;
static int PN, PR, PFIN, PWP, LG, LD, LK, LGM, LS, LX, LH, LHG, LKU, LKUI, LOM, LZE, LLZ, LKZI, LMP, LPTC, LMPR, LKTH,
    LKQ;
static double MAX_PITCH, SAT, MIN_FIN;
static double *P, *Q, *PA, VC[3];
static long *IA;
static int NA;

static FILE *in;
static double num(void)
{
    double v;
    if (fscanf(in, "%lf", &v) != 1) {
        fprintf(stderr, "mission: the case file ended early\n");
        exit(2);
    }
    return v;
}
static double *array(long *n)
{
    *n = (long)num();
    double *a = malloc(sizeof(double) * (size_t)(*n > 0 ? *n : 1));
    for (long i = 0; i < *n; i++) a[i] = num();
    return a;
}

static double clip(double x, double hi) { return x > hi ? hi : (x < -hi ? -hi : x); }
static double wrap(double a)
{
    double r = fmod(a + PI, 2.0 * PI);
    if (r < 0.0) r += 2.0 * PI;
    return r - PI;
}

/* -- actuators -------------------------------------------------------------------------------- */
static double act_rate(int kind, int o, double s, double c)
{
    if (kind == FIN) return clip((clip(c, PA[o + F_MAX]) - s) / PA[o + F_T], PA[o + F_RATE]);
    return (clip(c, PA[o + P_MAX]) - s) / PA[o + P_T];
}
static void act_forces(int kind, int o, double s, double ur, double tau[6])
{
    if (kind == FIN) {
        double q = ur * fabs(ur) * s;
        for (int i = 0; i < 6; i++) tau[i] += PA[o + F_FORCE + i] * q;
    } else {
        double a = s * fabs(s), b = ur * fabs(s);
        tau[0] += PA[o + P_KT] * a + PA[o + P_KTU] * b;
        tau[3] += PA[o + P_KQ] * a + PA[o + P_KQU] * b;
    }
}
static double act_allocate(int kind, int o, const double d[6], double ur)
{
    if (kind == FIN) {
        if (fabs(ur) < MIN_FIN) return 0.0;
        int row = (int)PA[o + F_PRIMARY];
        return d[row] / (PA[o + F_FORCE + row] * ur * fabs(ur));
    }
    double T = d[0];
    if (T == 0.0) return 0.0;
    double s = T > 0.0 ? 1.0 : -1.0, a = PA[o + P_KT], b = s * PA[o + P_KTU] * ur;
    double root = sqrt(b * b + 4.0 * a * fabs(T));
    return b >= 0.0 ? s * 2.0 * fabs(T) / (b + root) : s * (root - b) / (2.0 * a);
}
static double act_steady(int kind, int o, double c) { return clip(c, PA[o + (kind == FIN ? F_MAX : P_MAX)]); }

/* -- the path and the law ---------------------------------------------------------------------- */
static double relative_surge(const double *X)
{
    double cth = cos(X[4]);
    return X[6] - (cos(X[5]) * cth * VC[0] + sin(X[5]) * cth * VC[1] - sin(X[4]) * VC[2]);
}
/* out = x_e, y_e, z_e, pi_h, pi_v, L, z_path on leg k */
static void leg_errors(int k, double x, double y, double z, double out[7])
{
    int a = PWP + 3 * k;
    double dn = Q[a + 3] - Q[a], de = Q[a + 4] - Q[a + 1], dd = Q[a + 5] - Q[a + 2];
    double L = sqrt(dn * dn + de * de), c = dn / L, s = de / L;
    double xe = (x - Q[a]) * c + (y - Q[a + 1]) * s, ye = -(x - Q[a]) * s + (y - Q[a + 1]) * c;
    double f = xe / L, piv = atan2(-dd, L);
    if (f < 0.0) { f = 0.0; piv = 0.0; } /* the depth held before and past the leg: level there */
    else if (f > 1.0) { f = 1.0; piv = 0.0; }
    double zp = Q[a + 2] + f * dd;
    out[0] = xe; out[1] = ye; out[2] = (z - zp) * cos(piv); out[3] = atan2(de, dn); out[4] = piv;
    out[5] = L; out[6] = zp;
}
static int next_leg(int k, double x, double y)
{
    double e[7];
    leg_errors(k, x, y, 0.0, e);
    if (e[5] - e[0] > Q[PR]) return k;
    if (k + 2 < (int)Q[PN]) return k + 1;
    return Q[PFIN] != 0.0 ? -1 : k;
}
static double correction(int kind, double ye, double s)
{
    double D = Q[LD];
    if (kind == 0) return atan(ye / D);
    if (kind == 1) return atan((ye + Q[LK] * s) / D);
    return s + atan(ye / D);
}
static double guidance_rate(int kind, double ye, double s)
{
    double D = Q[LD];
    if (kind == 0) return 0.0;
    if (kind == 1) {
        double a = ye + Q[LK] * s;
        return D * ye / (D * D + a * a);
    }
    return Q[LGM] * D * ye / sqrt(D * D + ye * ye);
}
static double pitch_ref_rate(double thd, double thf)
{
    return clip((thd - thf) / Q[LPTC], Q[LMPR]);
}
/* The demand d and the outputs g (x_e, y_e, z_e, psi_d, theta_d, z_path, saturation, then the heading and
   surge errors and the pitch reference's rate for path_rates) at X; states X[o..o+7]. */
static void path_law(const double *X, int o, double d[6], double g[12])
{
    double e[7];
    leg_errors((int)X[o], X[0], X[1], X[2], e);
    double psid = e[3] - correction((int)Q[LG], e[1], X[o + 1]);
    double thd = e[4] + atan(e[2] / Q[LLZ]) + Q[LKZI] * X[o + 2], top = Q[LMP];
    g[6] = 0.0;
    if (thd > top) { thd = top; g[6] = 1.0; }
    else if (thd < -top) { thd = -top; g[6] = -1.0; }
    double ep = wrap(X[o + 3] - X[5]), er = X[o + 4] - X[11], eu = Q[LS] - relative_surge(X), N;
    double thrate = pitch_ref_rate(thd, X[o + 7]);
    const double *h = Q + LHG;
    if ((int)Q[LH] == 0) N = h[0] * ep + h[1] * er + h[2] * X[o + 5];
    else {
        double sigma = er + h[0] * ep;
        N = h[1] * sigma + h[2] * tanh(sigma / h[3]);
    }
    d[0] = Q[LX] + Q[LKU] * eu + Q[LKUI] * X[o + 6];
    d[1] = d[2] = d[3] = 0.0;
    d[4] = Q[LKTH] * (X[o + 7] - X[4]) + Q[LKQ] * (thrate - X[10]);
    d[5] = N;
    g[0] = e[0]; g[1] = e[1]; g[2] = e[2]; g[3] = psid; g[4] = thd; g[5] = e[6];
    g[7] = ep; g[8] = eu; g[9] = thrate;
}
static double pushes(double short_, double demand, double error)
{
    return (fabs(short_) > SAT * (1.0 + fabs(demand)) && short_ * error > 0.0) ? 1.0 : 0.0;
}
static void path_rates(const double *X, int o, const double d[6], const double sh[6], const double g[12], double *out)
{
    double ye = g[1], ze = g[2];
    out[o] = 0.0;
    out[o + 1] = guidance_rate((int)Q[LG], ye, X[o + 1]);
    int held = (g[6] * ze > 0.0) || pushes(sh[4], d[4], ze) != 0.0;
    out[o + 2] = held ? 0.0 : ze;
    double w = Q[LOM];
    out[o + 3] = X[o + 4];
    out[o + 4] = w * w * wrap(g[3] - X[o + 3]) - 2.0 * Q[LZE] * w * X[o + 4];
    out[o + 5] = pushes(sh[5], d[5], g[7]) != 0.0 ? 0.0 : g[7];
    out[o + 6] = pushes(sh[0], d[0], g[8]) != 0.0 ? 0.0 : g[8];
    out[o + 7] = g[9];
}

/* -- the model ---------------------------------------------------------------------------------- */
static int rhs6(const double *x, const double tau[6], double *out)
{
    double phi = x[3], th = x[4], psi = x[5], w[24];
    if (!(fabs(th) <= MAX_PITCH)) return 1;
    double cphi = cos(phi), sphi = sin(phi), cth = cos(th), sth = sin(th), cpsi = cos(psi), spsi = sin(psi);
    double R[9] = {cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth,
                   spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi,
                   -sth, cth * sphi, cth * cphi};
    for (int i = 0; i < 3; i++) w[9 + i] = R[i] * VC[0] + R[3 + i] * VC[1] + R[6 + i] * VC[2];
    for (int i = 0; i < 6; i++) w[12 + i] = x[6 + i] - (i < 3 ? w[9 + i] : 0.0);
    for (int i = 0; i < 6; i++) {
        double s = 0.0;
        for (int j = 0; j < 6; j++) s += P[6 * i + j] * w[12 + j];
        w[18 + i] = s;
    }
    double ur = w[12], vr = w[13], wr = w[14], pr = w[15], qr = w[16], rr = w[17];
    double p1x = w[18], p1y = w[19], p1z = w[20], p2x = w[21], p2y = w[22], p2z = w[23];
    double f[6];
    f[0] = tau[0] - (qr * p1z - rr * p1y);
    f[1] = tau[1] - (rr * p1x - pr * p1z);
    f[2] = tau[2] - (pr * p1y - qr * p1x);
    f[3] = tau[3] - (qr * p2z - rr * p2y + vr * p1z - wr * p1y);
    f[4] = tau[4] - (rr * p2x - pr * p2z + wr * p1x - ur * p1z);
    f[5] = tau[5] - (pr * p2y - qr * p2x + ur * p1y - vr * p1x);
    double W = P[72], B = P[73], xg = P[74], yg = P[75], zg = P[76], xb = P[77], yb = P[78], zb = P[79];
    f[0] -= (W - B) * sth;
    f[1] -= -(W - B) * cth * sphi;
    f[2] -= -(W - B) * cth * cphi;
    f[3] -= -(yg * W - yb * B) * cth * cphi + (zg * W - zb * B) * cth * sphi;
    f[4] -= (zg * W - zb * B) * sth + (xg * W - xb * B) * cth * cphi;
    f[5] -= -(xg * W - xb * B) * cth * sphi - (yg * W - yb * B) * sth;
    int n_terms = (int)P[80];
    const double *t = P + 81;
    for (int k = 0; k < n_terms; k++, t += TS) {
        double term = t[1];
        for (int j = 0; j < MF; j++) {
            int idx = (int)t[2 + 2 * j];
            if (idx < 0) break;
            double a = w[12 + idx], power = t[3 + 2 * j];
            term *= power == 1.0 ? a : (power == 2.0 ? a * fabs(a) : a * a);
        }
        f[(int)t[0]] += term;
    }
    for (int i = 0; i < 6; i++) {
        double s = 0.0;
        for (int j = 0; j < 6; j++) s += P[36 + 6 * i + j] * f[j];
        out[6 + i] = s;
    }
    double pp = x[9], qq = x[10], rq = x[11];
    out[6] += -(qq * w[11] - rq * w[10]);
    out[7] += -(rq * w[9] - pp * w[11]);
    out[8] += -(pp * w[10] - qq * w[9]);
    double u = x[6], v = x[7], ww = x[8];
    out[0] = R[0] * u + R[1] * v + R[2] * ww;
    out[1] = R[3] * u + R[4] * v + R[5] * ww;
    out[2] = R[6] * u + R[7] * v + R[8] * ww;
    out[3] = pp + (sphi * qq + cphi * rq) * sth / cth;
    out[4] = cphi * qq - sphi * rq;
    out[5] = (sphi * qq + cphi * rq) / cth;
    return 0;
}

/* -- the loop ----------------------------------------------------------------------------------- */
static void evaluate(const double *X, double tau[6], double d[6], double c[8], double g[12])
{
    path_law(X, 12 + NA, d, g);
    double ur = relative_surge(X);
    for (int j = 0; j < NA; j++) c[j] = act_allocate((int)IA[1 + 2 * j], (int)IA[2 + 2 * j], d, ur);
    for (int i = 0; i < 6; i++) tau[i] = 0.0;
    for (int j = 0; j < NA; j++) act_forces((int)IA[1 + 2 * j], (int)IA[2 + 2 * j], X[12 + j], ur, tau);
}
static int derivative(const double *X, double *out, double tau[6], double d[6], double c[8], double g[12])
{
    double sh[6] = {0, 0, 0, 0, 0, 0};
    evaluate(X, tau, d, c, g);
    double ur = relative_surge(X);
    for (int j = 0; j < NA; j++) {
        int kind = (int)IA[1 + 2 * j], o = (int)IA[2 + 2 * j];
        out[12 + j] = act_rate(kind, o, X[12 + j], c[j]);
        act_forces(kind, o, act_steady(kind, o, c[j]), ur, sh);
    }
    for (int i = 0; i < 6; i++) sh[i] = d[i] - sh[i];
    path_rates(X, 12 + NA, d, sh, g, out);
    return rhs6(X, tau, out);
}
static void record(double *rows, long row, int width, double t, const double *X, const double tau[6],
                   const double d[6], const double c[8], const double g[12])
{
    double *r = rows + row * width;
    r[0] = t;
    for (int i = 0; i < 12; i++) r[1 + i] = X[i];
    for (int i = 0; i < 6; i++) { r[13 + i] = tau[i]; r[19 + i] = d[i]; }
    for (int j = 0; j < NA; j++) { r[25 + j] = X[12 + j]; r[25 + NA + j] = c[j]; }
    for (int j = 0; j < 8; j++) r[25 + 2 * NA + j] = X[12 + NA + j];
    for (int j = 0; j < 6; j++) r[33 + 2 * NA + j] = g[j];
}

int main(int argc, char **argv)
{
    if (argc != 2 || !(in = fopen(argv[1], "r"))) {
        fprintf(stderr, "usage: mission CASE_FILE\n");
        return 2;
    }
    int *lay[] = {&TS, &MF, &FIN, &PROP, &F_T, &F_MAX, &F_RATE, &F_FORCE, &F_PRIMARY, &P_T, &P_MAX, &P_KT, &P_KQ,
                  &P_KTU, &P_KQU, &PN, &PR, &PFIN, &PWP, &LG, &LD, &LK, &LGM, &LS, &LX, &LH, &LHG, &LKU, &LKUI,
                  &LOM, &LZE, &LLZ, &LKZI, &LMP, &LPTC, &LMPR, &LKTH, &LKQ};
    for (size_t i = 0; i < sizeof lay / sizeof lay[0]; i++) *lay[i] = (int)num();
    MAX_PITCH = num(); SAT = num(); MIN_FIN = num();
    long n;
    P = array(&n); Q = array(&n); PA = array(&n);
    double *ia = array(&n);
    IA = malloc(sizeof(long) * (size_t)n);
    for (long i = 0; i < n; i++) IA[i] = (long)ia[i];
    NA = (int)IA[0];
    if (IA[1 + 2 * NA] != -1 || IA[2 + 2 * NA] != 0 || IA[3 + 2 * NA] != 1) {
        fprintf(stderr, "mission: this twin flies fins and propellers with allocated forces under path following\n");
        return 2;
    }
    for (int i = 0; i < 3; i++) VC[i] = num();
    double *x0 = array(&n), dt = num(), limits[12];
    long steps = (long)num(), every = (long)num();
    for (int i = 0; i < 12; i++) limits[i] = num();
    fclose(in);

    int ns = 12 + NA + 8, width = 25 + 2 * NA + 8 + 6;
    long rows_max = steps / every + 2, row = 0;
    double *rows = malloc(sizeof(double) * (size_t)(rows_max * width));
    double X[NS], S[NS], k[4][NS], tau[6], d[6], c[8], g[12];
    for (int i = 0; i < ns; i++) X[i] = x0[i];
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    evaluate(X, tau, d, c, g);
    record(rows, row++, width, 0.0, X, tau, d, c, g);
    const char *status = "done";
    long done_steps = steps;
    for (long step = 0; step < steps; step++) {
        double t = step * dt;
        int bad = 0;
        for (int st = 0; st < 4 && !bad; st++) {
            double h = st == 0 ? 0.0 : (st == 3 ? dt : 0.5 * dt);
            for (int i = 0; i < ns; i++) S[i] = X[i] + (st == 0 ? 0.0 : h * k[st - 1][i]);
            bad = derivative(S, k[st], tau, d, c, g);
        }
        if (bad) { status = "singular"; done_steps = step; break; }
        for (int i = 0; i < ns; i++) X[i] += dt / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
        int out = 0;
        for (int i = 0; i < 12; i++) out |= !(fabs(X[i]) <= limits[i]);
        if (out) { status = "diverged"; done_steps = step + 1; break; }
        int leg = next_leg((int)X[12 + NA], X[0], X[1]), finished = leg < 0;
        if (!finished) X[12 + NA] = (double)leg;
        if (finished || (step + 1) % every == 0 || step + 1 == steps) {
            evaluate(X, tau, d, c, g);
            record(rows, row++, width, (step + 1) * dt, X, tau, d, c, g);
        }
        if (finished) { status = "complete"; done_steps = step + 1; break; }
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double seconds = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
    printf("steps=%ld seconds=%.6f x=%.12f y=%.12f status=%s leg=%d recorded=%ld\n", done_steps, seconds, X[0], X[1],
           status, (int)X[12 + NA], row);
    free(rows);
    return 0;
}
