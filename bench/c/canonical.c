/*
 * The benchmark's canonical case in plain C99, for a side-by-side measure of native speed.
 *
 * paper-circle-2d: the 4-DOF model of Eq. (10)-(14) with the vu2023 numbers, surge and sway
 * actuated (Eq. 15-21), a computed-torque law (kp, kd) tracking the circle
 * x_d = cx + R cos(omega t + phase), y_d = cy + R sin(omega t + phase), classic RK4 with
 * the controller evaluated at every stage (continuous control), no disturbance, no current.
 * It is the algorithm of auvsim's kernel written out directly for this one case: the
 * reference is evaluated at t and t + dt/2 (the end of a step is the start of the next),
 * cos/sin of the heading once per stage, every record_every-th state stored in
 * preallocated arrays, and the divergence envelope checked after every step.
 *
 * Usage: canonical CASE_FILE
 * CASE_FILE holds whitespace-separated numbers, in this order (bench/run.py writes it):
 *   steps record_every dt
 *   x0[8]
 *   plant[16]   m xg yg X_udot X_wdot Y_vdot Y_rdot X_u X_uu Y_v Y_vv Z_0 Z_w Z_ww N_r N_rr
 *   M_inv[16]   inverse of the plant's mass matrix, row major
 *   model[16]   the controller's vehicle, same order as plant
 *   M_bar[4]    M11 - M12 M22^-1 M21 for the (u, v) split, row major
 *   K[4]        M12 M22^-1, row major
 *   kp kd
 *   cx cy R omega phase
 *   limits[8]   divergence envelope |x|, |y|, |z|, |psi|, |u|, |v|, |w|, |r|
 * Prints: steps=N seconds=S steps_per_second=R x=X y=Y recorded=K status=ok|diverged
 * (seconds: the integration loop only, by clock_gettime).
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef struct {
    double m, xg, yg, X_udot, X_wdot, Y_vdot, Y_rdot, X_u, X_uu, Y_v, Y_vv, Z_0, Z_w, Z_ww, N_r, N_rr;
} vehicle;

typedef struct {
    long steps, record_every;
    double dt, x0[8];
    vehicle plant, model;
    double M_inv[16], M_bar[4], K[4], kp, kd, cx, cy, R, omega, phase, limits[8];
} case_t;

/* (C(nu) + D(nu)) nu of Eq. (13)-(14), paper sign convention. */
static void coriolis_damping(const vehicle *v, double u, double vv, double w, double r, double f[4])
{
    double m = v->m;
    double a1 = v->X_udot * u + v->X_wdot * w;
    double a2 = v->Y_vdot * vv + v->Y_rdot * r;
    double c14 = -m * v->xg * r - a2;
    double c24 = -m * v->yg * r + a1;
    f[0] = -m * r * vv + c14 * r + (v->X_u + v->X_uu * fabs(u)) * u;
    f[1] = m * r * u + c24 * r + (v->Y_v + v->Y_vv * fabs(vv)) * vv;
    f[2] = v->Z_0 * fabs(u) * u + (v->Z_w + v->Z_ww * fabs(w)) * w;
    f[3] = -c14 * u - c24 * vv + (v->N_r + v->N_rr * fabs(r)) * r;
}

/* Desired x, y and their first two derivatives at t: ref = {x, y, x', y', x'', y''}. */
static void circle(const case_t *c, double t, double ref[6])
{
    double th = c->omega * t + c->phase, ct = cos(th), st = sin(th);
    double w = c->omega, R = c->R;
    ref[0] = c->cx + R * ct;
    ref[1] = c->cy + R * st;
    ref[2] = -R * w * st;
    ref[3] = R * w * ct;
    ref[4] = -R * (w * w) * ct;
    ref[5] = -R * (w * w) * st;
}

/* Closed-loop derivative at state x: computed torque on (u, v), then the plant. */
static void derivative(const case_t *c, const double x[8], const double ref[6], double k[8], double tau_out[2])
{
    double cp = cos(x[3]), sp = sin(x[3]);
    double u = x[4], v = x[5], w = x[6], r = x[7];
    /* output errors and commanded output accelerations */
    double ex = x[0] - ref[0], ey = x[1] - ref[1];
    double dex = (cp * u - sp * v) - ref[2], dey = (sp * u + cp * v) - ref[3];
    double px = ref[4] - c->kd * dex - c->kp * ex;
    double py = ref[5] - c->kd * dey - c->kp * ey;
    /* body accelerations, then tau = M_bar a + n1 - K n2 (Eq. 18) */
    double a0 = cp * px + sp * py + r * v;
    double a1 = -sp * px + cp * py - r * u;
    double n[4], f[4], g[4];
    coriolis_damping(&c->model, u, v, w, r, n);
    double t0 = n[0] - c->K[0] * n[2] - c->K[1] * n[3] + c->M_bar[0] * a0 + c->M_bar[1] * a1;
    double t1 = n[1] - c->K[2] * n[2] - c->K[3] * n[3] + c->M_bar[2] * a0 + c->M_bar[3] * a1;
    /* plant: M nu_dot = tau - (C + D) nu */
    coriolis_damping(&c->plant, u, v, w, r, f);
    g[0] = t0 - f[0];
    g[1] = t1 - f[1];
    g[2] = 0.0 - f[2];
    g[3] = 0.0 - f[3];
    k[0] = cp * u - sp * v;
    k[1] = sp * u + cp * v;
    k[2] = w;
    k[3] = r;
    for (int i = 0; i < 4; i++) {
        const double *Mi = c->M_inv + 4 * i;
        k[4 + i] = Mi[0] * g[0] + Mi[1] * g[1] + Mi[2] * g[2] + Mi[3] * g[3];
    }
    if (tau_out) {
        tau_out[0] = t0;
        tau_out[1] = t1;
    }
}

static int read_numbers(FILE *fp, double *out, int n)
{
    for (int i = 0; i < n; i++)
        if (fscanf(fp, "%lf", &out[i]) != 1)
            return 0;
    return 1;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s CASE_FILE\n", argv[0]);
        return 2;
    }
    FILE *fp = fopen(argv[1], "r");
    if (!fp) {
        perror(argv[1]);
        return 2;
    }
    case_t c;
    double head[3];
    int ok = read_numbers(fp, head, 3) && read_numbers(fp, c.x0, 8)
        && read_numbers(fp, (double *)&c.plant, 16) && read_numbers(fp, c.M_inv, 16)
        && read_numbers(fp, (double *)&c.model, 16) && read_numbers(fp, c.M_bar, 4)
        && read_numbers(fp, c.K, 4) && read_numbers(fp, &c.kp, 1) && read_numbers(fp, &c.kd, 1)
        && read_numbers(fp, &c.cx, 1) && read_numbers(fp, &c.cy, 1) && read_numbers(fp, &c.R, 1)
        && read_numbers(fp, &c.omega, 1) && read_numbers(fp, &c.phase, 1)
        && read_numbers(fp, c.limits, 8);
    fclose(fp);
    if (!ok) {
        fprintf(stderr, "%s: expected the numbers listed in canonical.c\n", argv[1]);
        return 2;
    }
    c.steps = (long)head[0];
    c.record_every = (long)head[1];
    c.dt = head[2];

    long n_rec = c.steps / c.record_every + 2;
    double *hist_t = malloc(sizeof(double) * n_rec);
    double *hist_x = malloc(sizeof(double) * 8 * n_rec);
    double *hist_tau = malloc(sizeof(double) * 2 * n_rec);
    if (!hist_t || !hist_x || !hist_tau) {
        fprintf(stderr, "out of memory\n");
        return 2;
    }

    double x[8], xs[8], k1[8], k2[8], k3[8], k4[8], tau[2];
    double ref0[6], ref1[6], ref2[6];
    for (int i = 0; i < 8; i++)
        x[i] = c.x0[i];
    const double dt = c.dt, h2 = 0.5 * dt, dt6 = dt / 6.0;
    long rec = 0, n;
    int diverged = 0;

    struct timespec start, stop;
    clock_gettime(CLOCK_MONOTONIC, &start);
    circle(&c, 0.0, ref0);
    for (n = 0; n <= c.steps; n++) {
        derivative(&c, x, ref0, k1, tau);
        if (n % c.record_every == 0 || n == c.steps) {
            hist_t[rec] = n * dt;
            for (int i = 0; i < 8; i++)
                hist_x[8 * rec + i] = x[i];
            hist_tau[2 * rec] = tau[0];
            hist_tau[2 * rec + 1] = tau[1];
            rec++;
        }
        if (n == c.steps)
            break;
        circle(&c, (2 * n + 1) * h2, ref1);
        circle(&c, (2 * n + 2) * h2, ref2);
        for (int i = 0; i < 8; i++)
            xs[i] = x[i] + h2 * k1[i];
        derivative(&c, xs, ref1, k2, NULL);
        for (int i = 0; i < 8; i++)
            xs[i] = x[i] + h2 * k2[i];
        derivative(&c, xs, ref1, k3, NULL);
        for (int i = 0; i < 8; i++)
            xs[i] = x[i] + dt * k3[i];
        derivative(&c, xs, ref2, k4, NULL);
        for (int i = 0; i < 8; i++)
            x[i] = x[i] + dt6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        for (int i = 0; i < 8; i++)
            if (!(fabs(x[i]) <= c.limits[i]))
                diverged = 1;
        if (diverged)
            break;
        for (int i = 0; i < 6; i++)
            ref0[i] = ref2[i];
    }
    clock_gettime(CLOCK_MONOTONIC, &stop);
    double seconds = (stop.tv_sec - start.tv_sec) + 1e-9 * (stop.tv_nsec - start.tv_nsec);
    long done = diverged ? n + 1 : c.steps;
    printf("steps=%ld seconds=%.6f steps_per_second=%.0f x=%.12f y=%.12f recorded=%ld status=%s\n",
           done, seconds, done / seconds, x[0], x[1], rec, diverged ? "diverged" : "ok");
    free(hist_t);
    free(hist_x);
    free(hist_tau);
    return 0;
}
