/* Contender `c-hand`: gear4's right-hand side and RK4 loop written by hand in C, the way a
   careful author would, independently of gearsym's generator (c_hand.py compiles it with the
   runtime's own flags, so that the comparison is kernel against kernel).

   The equations (those of python_rk4.py, from lagrange.gear4().rhs), with the mesh deflection
   u = a2 theta2 + a3 theta3 - e(t), the mesh force F = K_m(t) f(u) + C_m g(u) du/dt (f the
   backlash, g = [|u| > sigma or sigma <= 0] its gate):
       I1 th1''            = T_t(t) - T_l - D_t th1'
       (I2 + m2 r2^2) th2'' = T_l - k2 r2^2 th2 - c2 r2^2 th2' - a2 F
       (I3 + m3 r3^2) th3'' = T_h - k3 r3^2 th3 - c3 r3^2 th3' - a3 F
       I4 th4''            = T_m(t) - T_h - D_g th4'
   T_l = K_l (th1 - th2) + C_l (th1' - th2'), T_h = K_h (th4 - th3) + C_h (th4' - th3').

   What the author does by hand: every parameter product folded once per call (the inverse
   inertias multiplied in, the mesh damping folded into the velocity coefficients of each
   contact state, gap and contact, selected by the gate); the four harmonic excitations as
   unit phasors rotated by h/2 (two rotations per step, resynchronised with sin/cos every 256
   steps); the excitations at t + h reused as the next step's at t. */
#include <math.h>
#include <stdint.h>
#include <string.h>
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* the physical parameters, in this order (c_hand.py packs them) */
enum { I1, I2, I3, I4, M2, M3, R2, R3, BETA, KL, KH, K2, K3, CL, CH, C2, C3, CM, DT, DG, SIG,
       KM0, K0, FM, E0, FE, T1, T0, FI, TM0, TJ, WJ, NPAR };

typedef struct {
    double a2, a3, sig, km0, k0, e0, ed0;          /* mesh geometry, stiffness, error e(t) */
    double t1, t0, tm0, tj;                        /* torques */
    double pos[4][4], st[4], vel[2][4][4], dmp[2][4], it, im;   /* the rows' coefficients */
    double w[4];                                   /* angular frequencies: e, m, i, j */
} hand_t;

static void hand_prepare(const double *q, hand_t *c)
{
    const double sb = sin(q[BETA]), cb = cos(q[BETA]);
    const double a2 = q[R2] * (cb + sb), a3 = q[R3] * (cb - sb);
    const double i1 = 1.0 / q[I1], i4 = 1.0 / q[I4];
    const double i2 = 1.0 / (q[I2] + q[M2] * q[R2] * q[R2]);
    const double i3 = 1.0 / (q[I3] + q[M3] * q[R3] * q[R3]);
    const double k2 = q[K2] * q[R2] * q[R2], c2 = q[C2] * q[R2] * q[R2];
    const double k3 = q[K3] * q[R3] * q[R3], c3 = q[C3] * q[R3] * q[R3];
    int g;
    memset(c, 0, sizeof *c);
    c->a2 = a2; c->a3 = a3; c->sig = q[SIG]; c->km0 = q[KM0]; c->k0 = q[K0];
    c->w[0] = 2.0 * M_PI * q[FE]; c->w[1] = 2.0 * M_PI * q[FM]; c->w[2] = 2.0 * M_PI * q[FI];
    c->w[3] = q[WJ];
    c->e0 = q[E0]; c->ed0 = q[E0] * c->w[0];
    c->t1 = q[T1]; c->t0 = q[T0]; c->tm0 = q[TM0]; c->tj = q[TJ];
    c->pos[0][0] = -q[KL] * i1;         c->pos[0][1] = q[KL] * i1;
    c->pos[1][0] = q[KL] * i2;          c->pos[1][1] = (-q[KL] - k2) * i2;
    c->pos[2][2] = (-q[KH] - k3) * i3;  c->pos[2][3] = q[KH] * i3;
    c->pos[3][2] = q[KH] * i4;          c->pos[3][3] = -q[KH] * i4;
    c->st[1] = -a2 * i2;                c->st[2] = -a3 * i3;
    for (g = 0; g < 2; ++g) {
        const double cm = g ? q[CM] : 0.0;
        c->vel[g][0][0] = (-q[CL] - q[DT]) * i1;  c->vel[g][0][1] = q[CL] * i1;
        c->vel[g][1][0] = q[CL] * i2;
        c->vel[g][1][1] = (-q[CL] - c2 - a2 * cm * a2) * i2;
        c->vel[g][1][2] = -a2 * cm * a3 * i2;
        c->vel[g][2][1] = -a3 * cm * a2 * i3;
        c->vel[g][2][2] = (-q[CH] - c3 - a3 * cm * a3) * i3;
        c->vel[g][2][3] = q[CH] * i3;
        c->vel[g][3][2] = q[CH] * i4;             c->vel[g][3][3] = (-q[CH] - q[DG]) * i4;
        c->dmp[g][1] = a2 * cm * i2;              c->dmp[g][2] = a3 * cm * i3;
    }
    c->it = i1; c->im = i4;
}

/* the excitations from the phasors (sin, cos of w[k] t at 2k, 2k + 1) */
typedef struct { double e, ed, km, tt, tm; } hand_ex;

static inline void hand_excite(const double *ph, const hand_t *c, hand_ex *x)
{
    x->e = c->e0 * ph[0];
    x->ed = c->ed0 * ph[1];
    x->km = c->km0 + c->k0 * ph[2] * ph[2];
    x->tt = c->t1 + c->t0 * ph[4];
    x->tm = c->tm0 + c->tj * ph[6];
}

static inline void hand_rhs(const double *x, const hand_t *c, const hand_ex *e, double *k)
{
    const double u = c->a2 * x[1] + c->a3 * x[2] - e->e;
    const int above = u > c->sig, below = u < -c->sig;
    const int g = above | below | (c->sig <= 0.0);   /* no backlash: always in contact */
    const double stiff = e->km * (above ? u - c->sig : (below ? u + c->sig : 0.0));
    const double (*v)[4] = c->vel[g];
    k[0] = x[4]; k[1] = x[5]; k[2] = x[6]; k[3] = x[7];
    k[4] = (c->pos[0][0] * x[0] + c->pos[0][1] * x[1]) + e->tt * c->it
         + (v[0][0] * x[4] + v[0][1] * x[5]);
    k[5] = (c->pos[1][0] * x[0] + c->pos[1][1] * x[1]) + (c->st[1] * stiff + c->dmp[g][1] * e->ed)
         + ((v[1][0] * x[4] + v[1][1] * x[5]) + v[1][2] * x[6]);
    k[6] = (c->pos[2][3] * x[3] + c->pos[2][2] * x[2]) + (c->st[2] * stiff + c->dmp[g][2] * e->ed)
         + ((v[2][3] * x[7] + v[2][2] * x[6]) + v[2][1] * x[5]);
    k[7] = (c->pos[3][3] * x[3] + c->pos[3][2] * x[2]) + e->tm * c->im
         + (v[3][3] * x[7] + v[3][2] * x[6]);
}

static inline void hand_rotate(const double *a, const double *r, double *b)
{
    int k;
    for (k = 0; k < 8; k += 2) {
        b[k] = a[k] * r[k + 1] + a[k + 1] * r[k];
        b[k + 1] = a[k + 1] * r[k + 1] - a[k] * r[k];
    }
}

static void hand_phasors(const hand_t *c, double t, double *ph)
{
    int k;
    for (k = 0; k < 4; ++k) {
        ph[2 * k] = sin(c->w[k] * t);
        ph[2 * k + 1] = cos(c->w[k] * t);
    }
}

/* n_steps RK4 steps of size h from t0, x in place; with out non-null x0 and every `every`-th
   state (rows of 8). Returns n_steps. The signature of rk4_loop.c's bench_rk4. */
int64_t bench_rk4(double t0, double h, int64_t n_steps, int64_t every, double *x,
                  const double *q, double *out)
{
    hand_t c;
    hand_ex e0, eh, e1;
    double rot[8], ph0[8], phh[8], ph1[8], k1[8], k2[8], k3[8], k4[8], xs[8];
    const double hh = 0.5 * h, h6 = h / 6.0;
    int64_t n, row = 1;
    int i;
    if (every < 1) every = 1;
    hand_prepare(q, &c);
    for (i = 0; i < 4; ++i) {
        rot[2 * i] = sin(c.w[i] * hh);
        rot[2 * i + 1] = cos(c.w[i] * hh);
    }
    hand_phasors(&c, t0, ph0);
    hand_excite(ph0, &c, &e0);
    if (out) memcpy(out, x, sizeof(double) * 8);
    for (n = 0; n < n_steps; ++n) {
        if (n % 256 == 0 && n > 0) {
            hand_phasors(&c, t0 + (double)n * h, ph0);
            hand_excite(ph0, &c, &e0);
        }
        hand_rotate(ph0, rot, phh);
        hand_excite(phh, &c, &eh);
        hand_rotate(phh, rot, ph1);
        hand_excite(ph1, &c, &e1);
        hand_rhs(x, &c, &e0, k1);
        for (i = 0; i < 8; ++i) xs[i] = x[i] + hh * k1[i];
        hand_rhs(xs, &c, &eh, k2);
        for (i = 0; i < 8; ++i) xs[i] = x[i] + hh * k2[i];
        hand_rhs(xs, &c, &eh, k3);
        for (i = 0; i < 8; ++i) xs[i] = x[i] + h * k3[i];
        hand_rhs(xs, &c, &e1, k4);
        for (i = 0; i < 8; ++i) x[i] = x[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        memcpy(ph0, ph1, sizeof ph0);
        e0 = e1;
        if (out && (n + 1) % every == 0) {
            memcpy(out + row * 8, x, sizeof(double) * 8);
            ++row;
        }
    }
    return n_steps;
}
