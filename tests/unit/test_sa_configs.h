/* test_sa_configs.h - the shading-point / light configurations of test_solid_angle.c (grazing,
 * sliver, almost-tangent, huge, tiny, near-plane; each in a canonical frame and moved by a rigid
 * motion) and the one-call sampling helpers over them (scalar, or the block sampler when built
 * with PN_SA_TEST_BLOCK). Included once, by test_solid_angle.c. */
#ifndef PN_TEST_SA_CONFIGS_H
#define PN_TEST_SA_CONFIGS_H

/* ---- configurations ------------------------------------------------------------------------ */

typedef enum { L_TRI, L_PARA, L_DISK, L_SPHERE } light_kind;
typedef enum { DOM_LIGHT, DOM_DIR_CENTRE, DOM_DIR_NORMAL } domain_kind;

typedef struct light {
    light_kind k;
    pn_vec3 a, b, c; /* tri: v0 v1 v2; para: o e1 e2; disk: centre, normal; sphere: centre */
    double r;
} light;

typedef struct config {
    const char *name;
    light L;
    pn_vec3 x;
    domain_kind dom;
    int fallback; /* expected used_fallback */
} config;

/* A rigid motion (rotation by 0.7 rad about (1,2,3)/|.|, then a translation). */
static pn_vec3 rot(pn_vec3 v) {
    pn_vec3 k = pn_normalize(pn_v3(1, 2, 3));
    double c = cos(0.7), s = sin(0.7);
    return pn_add(pn_add(pn_scale(v, c), pn_scale(pn_cross(k, v), s)), pn_scale(k, pn_dot(k, v) * (1 - c)));
}

static config moved(config cf, int motion) {
    if (motion == 0) return cf;
    pn_vec3 T = pn_v3(0.3, -1.2, 2.5);
    cf.x = pn_add(rot(cf.x), T);
    light *L = &cf.L;
    if (L->k == L_TRI) {
        L->a = pn_add(rot(L->a), T); L->b = pn_add(rot(L->b), T); L->c = pn_add(rot(L->c), T);
    } else if (L->k == L_PARA) {
        L->a = pn_add(rot(L->a), T); L->b = rot(L->b); L->c = rot(L->c);
    } else if (L->k == L_DISK) {
        L->a = pn_add(rot(L->a), T); L->b = rot(L->b);
    } else {
        L->a = pn_add(rot(L->a), T);
    }
    return cf;
}

static light tri(pn_vec3 a, pn_vec3 b, pn_vec3 c) { light L = {L_TRI, a, b, c, 0}; return L; }
static light para(pn_vec3 o, pn_vec3 e1, pn_vec3 e2) { light L = {L_PARA, o, e1, e2, 0}; return L; }
static light disk(pn_vec3 c, pn_vec3 n, double r) { light L = {L_DISK, c, n, pn_v3(0, 0, 0), r}; return L; }
static light sphere(pn_vec3 c, double r) { light L = {L_SPHERE, c, pn_v3(0, 0, 0), pn_v3(0, 0, 0), r}; return L; }

static pn_vec3 centroid(const light *L) {
    switch (L->k) {
    case L_TRI: return pn_scale(pn_add(pn_add(L->a, L->b), L->c), 1.0 / 3.0);
    case L_PARA: return pn_add(L->a, pn_scale(pn_add(L->b, L->c), 0.5));
    default: return L->a;
    }
}

static pn_vec3 light_normal(const light *L) {
    switch (L->k) {
    case L_TRI: return pn_normalize(pn_cross(pn_sub(L->b, L->a), pn_sub(L->c, L->a)));
    case L_PARA: return pn_normalize(pn_cross(L->b, L->c));
    default: return pn_normalize(L->b);
    }
}

#define P3(x, y, z) pn_v3(x, y, z)
static const pn_vec3 Z = {0, 0, 1};

/* Canonical configurations: lights in z = 0 (size ~1) or centred at the origin. */
static int build_configs(config *out) {
    light T = tri(P3(0, 0, 0), P3(1, 0, 0), P3(0, 1, 0));
    light Tbig = tri(P3(0, 0, 0), P3(10, 0, 0), P3(0, 10, 0));
    light Tsl = tri(P3(0, 0, 0), P3(2, 0, 0), P3(1, 1e-3, 0));
    light R = para(P3(-0.5, -0.75, 0), P3(0.8, 0.6, 0), P3(-0.9, 1.2, 0)); /* a rotated 1 x 1.5 rectangle */
    light Rbig = para(P3(-5, -5, 0), P3(10, 0, 0), P3(0, 10, 0));
    light Rsl = para(P3(0, 0, 0), P3(2, 0, 0), P3(0, 2e-3, 0));
    light P = para(P3(0, 0, 0), P3(1, 0, 0), P3(0.6, 0.8, 0)); /* not a rectangle */
    light Pbig = para(P3(0, 0, 0), P3(10, 0, 0), P3(6, 8, 0));
    light Psl = para(P3(0, 0, 0), P3(1, 0, 0), P3(1, 1e-3, 0)); /* nearly collapsed */
    light D = disk(P3(0, 0, 0), Z, 1.0), Dbig = disk(P3(0, 0, 0), Z, 10.0);
    light S = sphere(P3(0, 0, 0), 1.0);
    int n = 0;
    const light *planar[4][4] = {{&T, &Tbig, &Tsl, NULL}, {&R, &Rbig, &Rsl, NULL}, {&P, &Pbig, &Psl, NULL}, {&D, &Dbig, &D, NULL}};
    const char *names[4] = {"tri", "rect", "para", "disk"};
    static char buf[64][48];
    for (int k = 0; k < 4; ++k) {
        const light *L = planar[k][0], *Lb = planar[k][1], *Ls = planar[k][2];
        pn_vec3 c = centroid(L), cb = centroid(Lb), cs = centroid(Ls);
        struct { const char *tag; const light *l; pn_vec3 x; domain_kind d; int fb; } list[] = {
            {"overhead", L, pn_add(c, P3(0.1, 0.05, 1.0)), DOM_LIGHT, 0},
            {"grazing", L, pn_add(c, P3(6.0, 2.0, 0.5)), DOM_LIGHT, 0},
            {"sliver", Ls, pn_add(cs, P3(0.05, 0.3, 0.4)), DOM_LIGHT, 0},
            {"tangent-out", L, pn_add(c, P3(1.5, 0.7, 1e-4)), DOM_LIGHT, 0},
            {"tangent-in", L, pn_add(c, P3(0.1, 0.05, 1e-5)), DOM_DIR_NORMAL, 0},
            {"huge", Lb, pn_add(cb, P3(0.3, 0.2, 1e-3)), DOM_DIR_NORMAL, 0},
            {"tiny", L, pn_add(c, P3(0.2, 0.1, 1e4)), DOM_LIGHT, 1},
            {"near-plane", L, pn_add(c, P3(0.1, 0.05, 1e-9)), DOM_LIGHT, 1},
        };
        for (size_t i = 0; i < sizeof list / sizeof list[0]; ++i) {
            if (k == 3 && strcmp(list[i].tag, "sliver") == 0) {
                /* A disk's "sliver" is seen edge-on from outside: a thin ellipse. */
                list[i].x = P3(3.0, 0.5, 0.02);
            }
            snprintf(buf[n], sizeof buf[n], "%s %s", names[k], list[i].tag);
            config cf = {buf[n], *list[i].l, list[i].x, list[i].d, list[i].fb};
            out[n++] = cf;
        }
    }
    struct { const char *name; pn_vec3 x; domain_kind d; int fb; } sph[] = {
        {"sphere medium", P3(0.5, 1.0, 2.5), DOM_DIR_CENTRE, 0},
        {"sphere touching", P3(0, 0, 1.000001), DOM_DIR_CENTRE, 0},
        {"sphere tiny", P3(3e3, -4e3, 0), DOM_DIR_CENTRE, 0}, /* 1.3e-7 sr: cone stays exact */
        {"sphere inside", P3(0.3, 0.2, 0.1), DOM_DIR_CENTRE, 1},
    };
    for (int i = 0; i < 4; ++i) {
        config cf = {sph[i].name, S, sph[i].x, sph[i].d, sph[i].fb};
        out[n++] = cf;
    }
    return n;
}

/* ---- light dispatch: the one-call helpers, and the prepared form ---- */

static void prepare(const config *cf, pn_sa_light *P) {
    const light *L = &cf->L;
    switch (L->k) {
    case L_TRI: pn_sa_prepare_triangle(P, cf->x, L->a, L->b, L->c); break;
    case L_PARA: pn_sa_prepare_parallelogram(P, cf->x, L->a, L->b, L->c); break;
    case L_DISK: pn_sa_prepare_disk(P, cf->x, L->a, L->b, L->r); break;
    default: pn_sa_prepare_sphere(P, cf->x, L->a, L->r); break;
    }
}

/* One sample of a prepared light: by the block sampler (one lane) in the block build where it
 * applies, else by the scalar one. */
static int draw(const pn_sa_light *P, pn_vec2 u, pn_rng *rng, pn_sa_sample *s) {
#ifdef PN_SA_TEST_BLOCK
    if (pn_sa_block_supported(P)) {
        double wx, wy, wz, yx, yy, yz, d, p;
        pn_sa_sample_block(P, 1, &u.x, &u.y, rng, &wx, &wy, &wz, &yx, &yy, &yz, &d, &p);
        memset(s, 0, sizeof *s);
        s->w = pn_v3(wx, wy, wz), s->y = pn_v3(yx, yy, yz), s->dist = d, s->pdf = p, s->tries = 1;
        s->used_fallback = pn_sa_uses_fallback(P);
        return p > 0.0;
    }
#endif
    return pn_sa_light_sample(P, u, rng, s);
}

static int light_sample(const config *cf, pn_vec2 u, pn_rng *rng, pn_sa_sample *s) {
    const light *L = &cf->L;
#ifdef PN_SA_TEST_BLOCK
    pn_sa_light P;
    prepare(cf, &P);
    if (pn_sa_block_supported(&P)) return draw(&P, u, rng, s);
#endif
    switch (L->k) {
    case L_TRI: return pn_sa_sample_triangle(cf->x, L->a, L->b, L->c, u, s);
    case L_PARA: return pn_sa_sample_parallelogram(cf->x, L->a, L->b, L->c, u, s);
    case L_DISK: return pn_sa_sample_disk(cf->x, L->a, L->b, L->r, u, rng, s);
    default: return pn_sa_sample_sphere(cf->x, L->a, L->r, u, s);
    }
}

static double light_pdf(const config *cf, pn_vec3 w) {
    const light *L = &cf->L;
    switch (L->k) {
    case L_TRI: return pn_sa_triangle_pdf(cf->x, L->a, L->b, L->c, w);
    case L_PARA: return pn_sa_parallelogram_pdf(cf->x, L->a, L->b, L->c, w);
    case L_DISK: return pn_sa_disk_pdf(cf->x, L->a, L->b, L->r, w);
    default: return pn_sa_sphere_pdf(cf->x, L->a, L->r, w);
    }
}

static bool light_fallback(const config *cf) {
    const light *L = &cf->L;
    switch (L->k) {
    case L_TRI: return pn_sa_triangle_uses_fallback(cf->x, L->a, L->b, L->c);
    case L_PARA: return pn_sa_parallelogram_uses_fallback(cf->x, L->a, L->b, L->c);
    case L_DISK: return pn_sa_disk_uses_fallback(cf->x, L->a, L->b, L->r);
    default: return pn_sa_sphere_uses_fallback(cf->x, L->a, L->r);
    }
}

/* The light's own 2D frame: origin, two axes, and the Jacobian |ax x ay| of (s, t) -> point. */
static void light_frame(const light *L, pn_vec3 *o, pn_vec3 *ax, pn_vec3 *ay) {
    if (L->k == L_TRI) { *o = L->a; *ax = pn_sub(L->b, L->a); *ay = pn_sub(L->c, L->a); }
    else if (L->k == L_PARA) { *o = L->a; *ax = L->b; *ay = L->c; }
    else { /* disk: (s, t) in [-1, 1]^2 times r along a tangent basis */
        pn_vec3 t, b;
        pn_basis(pn_normalize(L->b), &t, &b);
        *o = L->a; *ax = pn_scale(t, L->r); *ay = pn_scale(b, L->r);
    }
}

/* Coordinates of a point of the light's plane in light_frame. */
static pn_vec2 light_coords(const light *L, pn_vec3 y) {
    pn_vec3 o, ax, ay;
    light_frame(L, &o, &ax, &ay);
    pn_vec3 n = pn_cross(ax, ay), q = pn_sub(y, o);
    double nn = pn_dot(n, n);
    return pn_v2(pn_dot(pn_cross(q, ay), n) / nn, pn_dot(pn_cross(ax, q), n) / nn);
}

#endif
