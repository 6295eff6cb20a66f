/* FindFreeBubble of switchpot.navigation.bubbles in C: the clearance of a point of a small 2-D
 * scene (circles, segments, axis-aligned bounds) and the fixed and adaptive searches.
 *
 * Every value is the same double as the Python reference (switchpot.geometry._PointClearance,
 * Scene.clearance's arrays, bubbles.find_free_bubble / find_sized_bubble / _preferred): the same
 * IEEE operations on the same operands in the same order, compiled with -ffp-contract=off (no
 * fused multiply-add). The grid's cosines and sines are NumPy's, passed in by the caller (a
 * vectorised np.cos need not round as libm's cos does), as are the sample steps (np.linspace).
 *
 * The scene is packed by switchpot.navigation.native._pack:
 *   scene[0] number of circles nb, scene[1] number of segments ns, scene[2] 1 with bounds,
 *   scene[3..6] lox, loy, hix, hiy, then nb x (cx, cy, r), then ns x (ax, ay, abx, aby, den)
 *   with ab = b - a and den = abx*abx + aby*aby (the reference's own products and sum).
 */
#include <math.h>

#define NEED_TRIG 2
#define NOT_FINITE -2 /* a point that is not finite: the Python code's NaN rules apply */

/* The clearance of (px, py): the minimum over the circles, then the segments, then the bounds,
 * with Python's operations in its order. With early != 0, return 0 at the first obstacle closer
 * than need (min(values) >= need holds exactly when every value does, so the verdict is the
 * clearance's); otherwise, or when every value is >= need, *room is the clearance and 1 is
 * returned (0 for a clearance below need). */
static int measure(const double *scene, double px, double py, int early, double need,
                   double *room)
{
    long nb = (long)scene[0], ns = (long)scene[1];
    const double *ball = scene + 7, *seg = scene + 7 + 3 * nb;
    double out = INFINITY, kind, value;
    long k;
    if (nb > 0) {
        kind = INFINITY;
        for (k = 0; k < nb; k++, ball += 3) {
            double dx = px - ball[0], dy = py - ball[1];
            value = sqrt(dx * dx + dy * dy) - ball[2];
            if (early && !(value >= need))
                return 0;
            kind = kind < value ? kind : value;
        }
        out = out < kind ? out : kind;
    }
    if (ns > 0) {
        kind = INFINITY;
        for (k = 0; k < ns; k++, seg += 5) {
            double apx = px - seg[0], apy = py - seg[1], abx = seg[2], aby = seg[3];
            double t = seg[4] > 0.0 ? (apx * abx + apy * aby) / seg[4] : 0.0;
            double dx, dy;
            /* np.clip(t, 0, 1) = minimum(maximum(t, 0), 1) */
            t = t > 0.0 ? t : 0.0;
            t = t < 1.0 ? t : 1.0;
            dx = apx - t * abx;
            dy = apy - t * aby;
            value = sqrt(dx * dx + dy * dy);
            if (early && !(value >= need))
                return 0;
            kind = kind < value ? kind : value;
        }
        out = out < kind ? out : kind;
    }
    if (scene[2] != 0.0) {
        double lox = scene[3], loy = scene[4], hix = scene[5], hiy = scene[6];
        double a = px - lox, b = hix - px, x, y, inner;
        x = a < b ? a : b;
        a = py - loy;
        b = hiy - py;
        y = a < b ? a : b;
        inner = x < y ? x : y;
        if (inner >= 0.0) {
            value = inner;
        } else {
            double ox, oy;
            a = lox - px; b = px - hix;
            ox = a > b ? a : b;
            ox = ox > 0.0 ? ox : 0.0;
            a = loy - py; b = py - hiy;
            oy = a > b ? a : b;
            oy = oy > 0.0 ? oy : 0.0;
            value = -sqrt(ox * ox + oy * oy);
        }
        if (early && !(value >= need))
            return 0;
        out = out < value ? out : value;
    }
    *room = out;
    return out >= need;
}

static double clearance(const double *scene, double px, double py)
{
    double room;
    measure(scene, px, py, 0, 0.0, &room);
    return room;
}

/* clearance(scene, px, py) >= need, stopping at the first obstacle closer than need; when
 * free, *room is the clearance itself (every obstacle was measured). */
static int is_free(const double *scene, double px, double py, double need, double *room)
{
    return measure(scene, px, py, 1, need, room);
}

/* Scene.clearance of n points (x0, y0, x1, y1, ...) into out. */
void switchpot_clearance(const double *scene, long n, const double *points, double *out)
{
    long i;
    for (i = 0; i < n; i++)
        out[i] = clearance(scene, points[2 * i], points[2 * i + 1]);
}

/* find_free_bubble: the straight step (the target itself when in reach) when its bubble is
 * free, else the free grid centre r + xi_i (cos_j, sin_j) closest to the target (the first
 * such in the order i * directions + j). Returns 1 (found: out = centre), 0 (no free centre),
 * NEED_TRIG (the straight step is not free and trig = 0: call again with cos / sin set) or
 * NOT_FINITE. */
int switchpot_find_free(const double *scene, double rx, double ry, double gx, double gy,
                        double radius, double step, long directions, long radial_steps,
                        const double *xi, const double *cosb, const double *sinb, int trig,
                        double *out)
{
    double gapx = gx - rx, gapy = gy - ry, distance = hypot(gapx, gapy);
    double sx, sy, best = INFINITY;
    long i, j;
    int found = 0;
    if (!(isfinite(rx) && isfinite(ry) && isfinite(gx) && isfinite(gy)))
        return NOT_FINITE;
    if (distance <= step) {
        sx = gx;
        sy = gy;
    } else {
        double s = step / distance;
        sx = rx + gapx * s;
        sy = ry + gapy * s;
    }
    if (clearance(scene, sx, sy) >= radius) {
        out[0] = sx;
        out[1] = sy;
        return 1;
    }
    if (!trig)
        return NEED_TRIG;
    for (i = 0; i <= radial_steps; i++) {
        for (j = 0; j < directions; j++) {
            double cx = rx + xi[i] * cosb[j], cy = ry + xi[i] * sinb[j], dx, dy, d, room;
            dx = cx - gx;
            dy = cy - gy;
            d = sqrt(dx * dx + dy * dy);
            /* argmin over the free centres: the first of equal distances, so a centre no
             * closer than the best so far cannot change it, free or not */
            if (found && !(d < best))
                continue;
            if (!is_free(scene, cx, cy, radius, &room))
                continue;
            {
                best = d;
                out[0] = cx;
                out[1] = cy;
                found = 1;
            }
        }
    }
    return found;
}

static double threshold(double b, double f)
{
    double m = 0.0 > b ? 0.0 : b; /* Python's max(b, 0.0) */
    return b - (1.0 - f) * m;
}

/* bubbles._preferred: the size to take (>= 0) or -1 (the sizes not yet searched may change
 * the choice). */
static long preferred(const double *progress, long n, double rest, double f)
{
    double known = progress[0], high, low;
    long i;
    for (i = 1; i < n; i++)
        if (progress[i] > known)
            known = progress[i];
    if (known == -INFINITY && rest == -INFINITY)
        return 0;
    high = threshold(rest > known ? rest : known, f);
    low = threshold(known, f);
    for (i = 0; i < n; i++) {
        if (progress[i] >= high)
            return i;
        if (progress[i] >= low)
            return -1;
    }
    return -1;
}

#define MAX_SIZES 64

/* find_sized_bubble: returns 1 (out = centre x, y and the index of its radius), 0 (no free
 * centre for any size), NEED_TRIG or NOT_FINITE (as in switchpot_find_free), -1 (n out of
 * range). fractions has radial_steps + 1
 * entries, cosb / sinb directions; radii and steps n (n <= MAX_SIZES, largest first). */
int switchpot_find_sized(const double *scene, double rx, double ry, double gx, double gy,
                         double Ri, long n, const double *radii, const double *steps,
                         long directions, long radial_steps, double preference,
                         const double *fractions, const double *cosb, const double *sinb,
                         int trig, double *out)
{
    double gapx = gx - rx, gapy = gy - ry, distance = hypot(gapx, gapy);
    double progress[MAX_SIZES], bx[MAX_SIZES], by[MAX_SIZES], broom[MAX_SIZES];
    long k, i, j, chosen = -1;
    if (n < 1 || n > MAX_SIZES)
        return -1;
    if (!(isfinite(rx) && isfinite(ry) && isfinite(gx) && isfinite(gy)))
        return NOT_FINITE;
    {
        double sx, sy;
        if (distance <= steps[0]) {
            sx = gx;
            sy = gy;
        } else {
            double s = steps[0] / distance;
            sx = rx + gapx * s;
            sy = ry + gapy * s;
        }
        if (clearance(scene, sx, sy) >= Ri + radii[0]) {
            out[0] = sx;
            out[1] = sy;
            out[2] = 0.0;
            return 1;
        }
    }
    if (distance <= steps[0]) {
        double room = clearance(scene, gx, gy);
        for (k = 0; k < n; k++) {
            if (distance <= steps[k] && room >= Ri + radii[k]) {
                out[0] = gx;
                out[1] = gy;
                out[2] = (double)k;
                return 1;
            }
        }
    }
    if (!trig)
        return NEED_TRIG;
    for (k = 0; k < n; k++) {
        double xi = steps[k], need = Ri + radii[k], best = INFINITY, room, sx, sy, rest;
        int found = 0;
        if (distance <= xi) {
            sx = gx;
            sy = gy;
        } else {
            double s = xi / distance;
            sx = rx + gapx * s;
            sy = ry + gapy * s;
        }
        /* the candidates in the reference's order: the straight step, then the grid */
        for (i = -1; i <= radial_steps; i++) {
            for (j = (i < 0 ? directions - 1 : 0); j < directions; j++) {
                double cx, cy, dx, dy, d;
                if (i < 0) {
                    cx = sx;
                    cy = sy;
                } else {
                    /* unit = outer(fractions, cos(beta)); centre = r + xi * unit */
                    cx = rx + xi * (fractions[i] * cosb[j]);
                    cy = ry + xi * (fractions[i] * sinb[j]);
                }
                dx = cx - gx;
                dy = cy - gy;
                d = sqrt(dx * dx + dy * dy);
                if (found && !(d < best)) /* cannot become the best (see find_free) */
                    continue;
                if (!is_free(scene, cx, cy, need, &room))
                    continue;
                {
                    best = d;
                    bx[k] = cx;
                    by[k] = cy;
                    broom[k] = room;
                    found = 1;
                }
            }
        }
        progress[k] = found ? distance - best : -INFINITY;
        if (!found)
            broom[k] = 0.0;
        if (k + 1 < n) {
            /* Python's min(steps[k + 1], distance) */
            rest = distance < steps[k + 1] ? distance : steps[k + 1];
        } else {
            rest = -INFINITY;
        }
        chosen = preferred(progress, k + 1, rest, preference);
        if (chosen >= 0)
            break;
    }
    if (chosen < 0 || progress[chosen] == -INFINITY)
        return 0;
    /* the largest size free at that centre (each larger size's step limit is longer) */
    for (k = 0; k <= chosen; k++) {
        if (broom[chosen] >= Ri + radii[k]) {
            out[0] = bx[chosen];
            out[1] = by[chosen];
            out[2] = (double)k;
            return 1;
        }
    }
    return -1; /* unreachable: the chosen size itself is free there */
}

/* BubbleChain.enclosing of a 2-D plan: the last index i with |centre_i - p| <= radius_i
 * (np.linalg.norm of a row of two: sqrt(dx*dx + dy*dy)), or -1 when none holds p. */
long switchpot_enclosing(const double *centres, const double *radii, long n, double px,
                         double py)
{
    long i;
    for (i = n - 1; i >= 0; i--) {
        double dx = centres[2 * i] - px, dy = centres[2 * i + 1] - py;
        if (sqrt(dx * dx + dy * dy) <= radii[i])
            return i;
    }
    return -1;
}

/* The constant arguments of a search, set up once per scene and sampling (the ctypes call
 * then converts six arguments, not seventeen). */
typedef struct {
    const double *scene;
    double Ri;
    long n;
    const double *radii;
    const double *steps;
    long directions;
    long radial_steps;
    double preference;
    const double *fractions; /* find_sized: step fractions; find_free: the steps xi */
    const double *cosb;
    const double *sinb;
    double *out;
} switchpot_search;

int switchpot_search_sized(const switchpot_search *c, double rx, double ry, double gx,
                           double gy, int trig)
{
    return switchpot_find_sized(c->scene, rx, ry, gx, gy, c->Ri, c->n, c->radii, c->steps,
                                c->directions, c->radial_steps, c->preference, c->fractions,
                                c->cosb, c->sinb, trig, c->out);
}

/* find_free_bubble with radius = Ri and step = steps[0]. */
int switchpot_search_free(const switchpot_search *c, double rx, double ry, double gx,
                          double gy, int trig)
{
    return switchpot_find_free(c->scene, rx, ry, gx, gy, c->Ri, c->steps[0], c->directions,
                               c->radial_steps, c->fractions, c->cosb, c->sinb, trig, c->out);
}

/* -- one "run" decision of Navigator.decide ------------------------------------------------
 * The plan's target, FindFreeBubble, the new bubble's frame and CheckDynamicFeasibility (the
 * controller's Lyapunov function through its CasADi-generated C, certified_gain's arithmetic)
 * for the navigator's default settings. Whatever this does not cover returns DECIDE_PYTHON and
 * the Python decision runs instead (it also raises what must be raised). */

typedef long long switchpot_casadi_int;
typedef int (*switchpot_casadi_fn)(const double **arg, double **res, switchpot_casadi_int *iw,
                                   double *w, int mem);

#define DECIDE_STAY 0
#define DECIDE_SWITCH 1
#define DECIDE_PYTHON -1
#define DECIDE_MAX_CHI 64

typedef struct {
    const switchpot_search *search; /* the FindFreeBubble search (fixed: Ri = Ro, steps[0] = xi_m) */
    int adaptive;                   /* find_sized (1) or find_free (0, radius fixed_R) */
    double fixed_R;
    const double *plan_centres;     /* n_plan x 2 */
    const double *plan_radii;
    const long *plan_target;        /* each plan bubble's target index (its parent, or itself) */
    long n_plan;
    const double *x;                /* the state (copied in by the caller) */
    long px, py, heading;
    double goal_x, goal_y;
    int step_axis;                  /* bubble_axis == "step" */
    /* per kind (0 = B, 1 = A): the Lyapunov function and its buffers, chi_m by radius */
    switchpot_casadi_fn lyapunov[2];
    const double **arg[2];
    double **res[2];
    switchpot_casadi_int *iw[2];
    double *w[2];
    double *theta;                  /* 5 entries: [0, x, y, angle, R] */
    long n_chi[2];
    const double *chi_R[2];
    const double *chi_value[2];
    double B_norm, U_KE_max, tau_max, kp_fraction;
    double *out; /* kind, x, y, angle, R index, Kp, at_goal */
} switchpot_decide;

static int frame_angle(double cx, double cy, double tx, double ty, double fallback,
                       double *angle)
{
    /* Navigator._frame: atan2 of the axis, or the fallback for a zero one; wrap_angle */
    double dx = tx - cx, dy = ty - cy, a, turns, c;
    a = hypot(dx, dy) > 1e-9 ? atan2(dy, dx) : fallback;
    if (!isfinite(a))
        return 0;
    turns = (a - M_PI) / (2 * M_PI);
    c = ceil(turns);
    *angle = a - (2 * M_PI) * c;
    return isfinite(*angle);
}

int switchpot_decide_run(const switchpot_decide *c, double bx, double by, int trig)
{
    const switchpot_search *s = c->search;
    double hx = c->x[c->px], hy = c->x[c->py], tx, ty, cx, cy, R, sx, sy, angle, d;
    double tox, toy, U_sigma, U_KE, upper_torque, lower, upper_kinetic, upper, chi = 0.0;
    long i, k, size = 0;
    int status, at_goal, kind, found_chi = 0;
    /* the target: the parent of the last plan bubble enclosing the bubble's centre */
    for (i = c->n_plan - 1; i >= 0; i--) {
        double ex = c->plan_centres[2 * i] - bx, ey = c->plan_centres[2 * i + 1] - by;
        if (sqrt(ex * ex + ey * ey) <= c->plan_radii[i])
            break;
    }
    if (i < 0) {
        /* left the plan's union: the plan bubble whose centre is nearest (np.argmin: the
         * first of equal distances) */
        double best = INFINITY;
        for (k = 0; k < c->n_plan; k++) {
            double ex = c->plan_centres[2 * k] - bx, ey = c->plan_centres[2 * k + 1] - by;
            double e = sqrt(ex * ex + ey * ey);
            if (k == 0 || e < best) {
                best = e;
                i = k;
            }
        }
        if (i < 0 || !isfinite(best))
            return DECIDE_PYTHON;
    }
    tx = c->plan_centres[2 * c->plan_target[i]];
    ty = c->plan_centres[2 * c->plan_target[i] + 1];
    if (c->adaptive) {
        status = switchpot_find_sized(s->scene, hx, hy, tx, ty, s->Ri, s->n, s->radii, s->steps,
                                      s->directions, s->radial_steps, s->preference,
                                      s->fractions, s->cosb, s->sinb, trig, s->out);
    } else {
        status = switchpot_find_free(s->scene, hx, hy, tx, ty, s->Ri, s->steps[0],
                                     s->directions, s->radial_steps, s->fractions, s->cosb,
                                     s->sinb, trig, s->out);
    }
    if (status == NEED_TRIG) {
        c->out[0] = tx; /* the target, for the caller's cosines */
        c->out[1] = ty;
        return NEED_TRIG;
    }
    if (status == 0)
        return DECIDE_STAY;
    if (status != 1)
        return DECIDE_PYTHON;
    cx = s->out[0];
    cy = s->out[1];
    if (c->adaptive) {
        size = (long)s->out[2];
        R = s->radii[size];
    } else {
        R = c->fixed_R;
    }
    sx = cx - hx;
    sy = cy - hy;
    /* at_goal is math.hypot(...) <= 1e-12 (CPython's own hypot): decided here only where
     * libm's hypot agrees whatever their last bits */
    d = hypot(cx - c->goal_x, cy - c->goal_y);
    if (d <= 0.5e-12)
        at_goal = 1;
    else if (d > 2e-12)
        at_goal = 0;
    else
        return DECIDE_PYTHON;
    kind = at_goal ? 1 : 0;
    tox = tx;
    toy = ty;
    if (at_goal || (c->step_axis && hypot(sx, sy) > 1e-9)) {
        tox = cx + sx;
        toy = cy + sy;
    }
    if (!frame_angle(cx, cy, tox, toy, c->x[c->heading], &angle))
        return DECIDE_PYTHON;
    if (!(isfinite(cx) && isfinite(cy) && isfinite(R) && R > 0))
        return DECIDE_PYTHON;
    for (k = 0; k < c->n_chi[kind]; k++) {
        if (c->chi_R[kind][k] == R) {
            chi = c->chi_value[kind][k];
            found_chi = 1;
            break;
        }
    }
    if (!found_chi)
        return DECIDE_PYTHON; /* chi_m not computed yet: Python computes and keeps it */
    c->theta[0] = 0.0;
    c->theta[1] = cx;
    c->theta[2] = cy;
    c->theta[3] = angle;
    c->theta[4] = R;
    if (c->lyapunov[kind](c->arg[kind], c->res[kind], c->iw[kind], c->w[kind], 0))
        return DECIDE_PYTHON;
    U_sigma = c->res[kind][1][0] + 0.0; /* certified_gain: float(U_sigma0 + margin) */
    U_KE = c->res[kind][2][0];
    upper_torque = c->tau_max / (c->B_norm * chi);
    c->out[0] = kind;
    c->out[1] = cx;
    c->out[2] = cy;
    c->out[3] = angle;
    c->out[4] = (double)size;
    c->out[6] = at_goal;
    if (!(0 <= U_sigma && U_sigma < 1))
        return DECIDE_STAY;
    lower = U_KE / (1 - U_sigma);
    upper_kinetic = U_sigma > 0 ? (c->U_KE_max - U_KE) / U_sigma : INFINITY;
    if (!(lower < upper_kinetic && lower < upper_torque))
        return DECIDE_STAY;
    upper = upper_torque < upper_kinetic ? upper_torque : upper_kinetic; /* Python's min */
    c->out[5] = lower + c->kp_fraction * (upper - lower);
    return DECIDE_SWITCH;
}
