/* embree_baseline.c - the Embree 3 packet baseline of `make bench` (docs/performance.md): the canonical
 * estimator written the way a float renderer on Embree would write it, to measure penumbra's
 * shadow-ray throughput against side by side on the same machine, in the same run.
 *
 * Per pixel: one eye ray at the pixel centre (rtcIntersect1 against the camera-visible shapes),
 * 64 area samples on the first light (8x8 jittered strata, xorshift floats), the shadow rays as
 * four rtcOccluded16 packets (default incoherent flag, tnear/tfar offsets of 1e-4: the usual
 * epsilon of float renderers), accumulating L cos cos / r^2 / pdf. FTZ/DAZ set in every thread.
 * Geometry: triangles, meshes and parallelograms (the canonical benchmark scenes' shapes).
 *
 * usage: penumbra-embree-baseline SCENE [--resolution WxH] [--shadow-rays 64] [--threads T]
 *        [--output FILE.exr]
 * prints one JSON object: samples, wall_seconds, cpu_seconds, samples_per_second, mean (the image
 * mean of E, a sanity check against penumbra's). --output also writes the image, as
 * penumbra's two layers: radiance albedo / pi E of the shape hit, and the variance of that mean
 * (E from the light's first radiance channel for all three: the benchmark scenes' lights are
 * grey), for `make bench`'s time to an error side by side with penumbra's. */
#define _POSIX_C_SOURCE 200809L
#include <embree3/rtcore.h>
#include <math.h>
#include <pmmintrin.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <xmmintrin.h>

#include "penumbra/geometry/camera.h"
#include "penumbra/image/exr_io.h"
#include "penumbra/image/image.h"
#include "penumbra/scene/scene.h"
#include "penumbra/util/threads.h"

enum { MASK_CAMERA = 1, MASK_SHADOW = 2 };

typedef struct job {
    RTCScene scene;
    pn_camera_frame cam;
    float lp[3], la[3], lb[3], ln[3], larea, lrad;
    int width, height, spr;
    atomic_int next_row;
    double sum; /* guarded by lock */
    float *out, *out_var; /* --output: width x height x 3 radiances and their variances, else NULL */
    const pn_scene *sc;
    double cpu; /* the threads' CPU seconds, each read on its own clock (as penumbra's render); guarded by lock */
    pthread_mutex_t lock;
} job;

static double now(clockid_t c) {
    struct timespec ts;
    clock_gettime(c, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static inline float next_float(uint32_t *s) {
    uint32_t x = *s;
    x ^= x << 13, x ^= x >> 17, x ^= x << 5;
    *s = x;
    return (x >> 8) * (1.0f / 16777216.0f);
}

static void *worker(void *arg) {
    job *jb = arg;
    double c0 = now(CLOCK_THREAD_CPUTIME_ID);
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    double local = 0.0;
    int side = (int)sqrtf((float)jb->spr);
    for (int row; (row = atomic_fetch_add(&jb->next_row, 1)) < jb->height;) {
        uint32_t rng = 0x9E3779B9u ^ (uint32_t)(row * 2654435761u);
        for (int col = 0; col < jb->width; ++col) {
            pn_vec3 o, d;
            pn_camera_ray(&jb->cam, col + 0.5, row + 0.5, &o, &d);
            struct RTCRayHit rh;
            rh.ray.org_x = (float)o.x, rh.ray.org_y = (float)o.y, rh.ray.org_z = (float)o.z;
            rh.ray.dir_x = (float)d.x, rh.ray.dir_y = (float)d.y, rh.ray.dir_z = (float)d.z;
            rh.ray.tnear = 0.0f, rh.ray.tfar = INFINITY, rh.ray.time = 0.0f;
            rh.ray.mask = MASK_CAMERA, rh.ray.id = 0, rh.ray.flags = 0;
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(jb->scene, &ctx, &rh);
            if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
            float t = rh.ray.tfar;
            float x[3] = {rh.ray.org_x + t * rh.ray.dir_x, rh.ray.org_y + t * rh.ray.dir_y, rh.ray.org_z + t * rh.ray.dir_z};
            float n[3] = {rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z};
            float nl = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            if (n[0] * rh.ray.dir_x + n[1] * rh.ray.dir_y + n[2] * rh.ray.dir_z > 0) nl = -nl;
            for (int k = 0; k < 3; ++k) n[k] /= nl;
            float pixel = 0.0f;
            double pixel2 = 0.0; /* --output: the sum of squares, for the variance */
            for (int base = 0; base < jb->spr; base += 16) {
                _Alignas(64) int valid[16];
                struct RTCRay16 r;
                float w[16];
                for (int l = 0; l < 16; ++l) {
                    int s = base + l;
                    valid[l] = 0;
                    w[l] = 0.0f;
                    if (s >= jb->spr) continue;
                    float u = ((s % side) + next_float(&rng)) / side, v = ((s / side) + next_float(&rng)) / side;
                    float y[3], dd[3];
                    for (int k = 0; k < 3; ++k) y[k] = jb->lp[k] + u * jb->la[k] + v * jb->lb[k], dd[k] = y[k] - x[k];
                    float r2 = dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2];
                    float cx = (n[0] * dd[0] + n[1] * dd[1] + n[2] * dd[2]);
                    float cy = -(jb->ln[0] * dd[0] + jb->ln[1] * dd[1] + jb->ln[2] * dd[2]);
                    if (cx <= 0.0f || cy <= 0.0f) continue;
                    w[l] = jb->lrad * jb->larea * cx * cy / (r2 * r2);
                    r.org_x[l] = x[0], r.org_y[l] = x[1], r.org_z[l] = x[2];
                    r.dir_x[l] = dd[0], r.dir_y[l] = dd[1], r.dir_z[l] = dd[2];
                    r.tnear[l] = 1e-4f, r.tfar[l] = 1.0f - 1e-4f, r.time[l] = 0.0f;
                    r.mask[l] = MASK_SHADOW, r.id[l] = (unsigned)l, r.flags[l] = 0;
                    valid[l] = -1;
                }
                rtcOccluded16(valid, jb->scene, &ctx, &r);
                for (int l = 0; l < 16; ++l)
                    if (valid[l] && r.tfar[l] != -INFINITY) {
                        pixel += w[l];
                        if (jb->out) pixel2 += (double)w[l] * w[l];
                    }
            }
            local += pixel / jb->spr;
            if (jb->out) {
                const double *rho = jb->sc->materials[jb->sc->shapes[rh.hit.geomID].material].albedo;
                double n = jb->spr, mean = pixel / n;
                double var = n > 1 ? (pixel2 - n * mean * mean) / (n - 1) / n : 0.0; /* of the mean */
                size_t at = 3 * ((size_t)row * jb->width + col);
                for (int c = 0; c < 3; ++c) {
                    double k = rho[c] / PN_PI;
                    jb->out[at + c] = (float)(k * mean);
                    jb->out_var[at + c] = (float)(k * k * (var > 0.0 ? var : 0.0));
                }
            }
        }
    }
    pthread_mutex_lock(&jb->lock);
    jb->sum += local;
    jb->cpu += now(CLOCK_THREAD_CPUTIME_ID) - c0;
    pthread_mutex_unlock(&jb->lock);
    return NULL;
}

static void team_work(void *jb) { worker(jb); }

/* Shapes as Embree geometry: parallelograms as quads, triangles and meshes as triangles. */
static int add_shape(RTCDevice dev, RTCScene scene, const pn_geometry *g, unsigned mask) {
    RTCGeometry geo;
    if (g->type == PN_SHAPE_PARALLELOGRAM) {
        geo = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_QUAD);
        float *v = rtcSetNewGeometryBuffer(geo, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, 4);
        unsigned *ix = rtcSetNewGeometryBuffer(geo, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, 16, 1);
        pn_vec3 o = g->u.parallelogram.origin, a = g->u.parallelogram.edge1, b = g->u.parallelogram.edge2;
        pn_vec3 c[4] = {o, pn_add(o, a), pn_add(pn_add(o, a), b), pn_add(o, b)};
        for (int k = 0; k < 4; ++k) v[3 * k] = (float)c[k].x, v[3 * k + 1] = (float)c[k].y, v[3 * k + 2] = (float)c[k].z, ix[k] = (unsigned)k;
    } else if (g->type == PN_SHAPE_TRIANGLE || g->type == PN_SHAPE_MESH) {
        size_t nt = g->type == PN_SHAPE_MESH ? g->u.mesh.ntriangles : 1;
        geo = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
        float *v = rtcSetNewGeometryBuffer(geo, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, 3 * nt);
        unsigned *ix = rtcSetNewGeometryBuffer(geo, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, nt);
        for (size_t t = 0; t < nt; ++t)
            for (int k = 0; k < 3; ++k) {
                pn_vec3 p = g->type == PN_SHAPE_MESH ? g->u.mesh.positions[g->u.mesh.indices[t][k]] : g->u.triangle.v[k];
                v[9 * t + 3 * k] = (float)p.x, v[9 * t + 3 * k + 1] = (float)p.y, v[9 * t + 3 * k + 2] = (float)p.z;
                ix[3 * t + k] = (unsigned)(3 * t + k);
            }
    } else {
        return -1;
    }
    rtcSetGeometryMask(geo, mask);
    rtcCommitGeometry(geo);
    rtcAttachGeometry(scene, geo);
    rtcReleaseGeometry(geo);
    return 0;
}

int main(int argc, char **argv) {
    const char *path = NULL;
    int width = 512, height = 512, spr = 64, threads = 1;
    const char *output = NULL;
    for (int i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "--resolution") && i + 1 < argc && sscanf(argv[i + 1], "%dx%d", &width, &height) == 2) ++i;
        else if (!strcmp(argv[i], "--shadow-rays") && i + 1 < argc) spr = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--threads") && i + 1 < argc) threads = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--output") && i + 1 < argc) output = argv[++i];
        else if (argv[i][0] != '-' && !path) path = argv[i];
        else return fprintf(stderr, "penumbra-embree-baseline: bad argument %s\n", argv[i]), 2;
    }
    int side = (int)sqrt((double)spr);
    if (!path || width < 1 || height < 1 || threads < 1 || threads > 256 || side * side != spr || spr > 1024) {
        fprintf(stderr, "usage: penumbra-embree-baseline SCENE [--resolution WxH] [--shadow-rays N (a square)] [--threads T] [--output FILE.exr]\n");
        return 2;
    }
    pn_scene sc;
    pn_error err = {0};
    if (pn_scene_load(path, &sc, &err)) return fprintf(stderr, "penumbra-embree-baseline: %s\n", err.msg), err.status;
    if (sc.nlights < 1 || sc.lights[0].geom.type != PN_SHAPE_PARALLELOGRAM)
        return fprintf(stderr, "penumbra-embree-baseline: %s: lights[0]: must be a parallelogram\n", path), 2;
    pn_team team;
    pn_team_start(&team, threads - 1);
    RTCDevice dev = rtcNewDevice(NULL);
    RTCScene scene = rtcNewScene(dev);
    for (size_t i = 0; i < sc.nshapes; ++i)
        if (add_shape(dev, scene, &sc.shapes[i].geom, MASK_SHADOW | (sc.shapes[i].visible_to_camera ? MASK_CAMERA : 0)))
            return fprintf(stderr, "penumbra-embree-baseline: %s: shapes[%zu]: disks and spheres not supported\n", path, i), 2;
    rtcCommitScene(scene);
    if (rtcGetDeviceError(dev) != RTC_ERROR_NONE) return fprintf(stderr, "penumbra-embree-baseline: Embree error\n"), 1;

    static job jb;
    jb.scene = scene;
    sc.film.width = width, sc.film.height = height;
    pn_camera_frame_init(&jb.cam, &sc.camera, &sc.film);
    const pn_geometry *lg = &sc.lights[0].geom;
    pn_vec3 lp = lg->u.parallelogram.origin, la = lg->u.parallelogram.edge1, lb = lg->u.parallelogram.edge2;
    pn_vec3 lc = pn_cross(la, lb);
    pn_vec3 ln = pn_normalize(lc);
    float *dst[4] = {jb.lp, jb.la, jb.lb, jb.ln};
    pn_vec3 src[4] = {lp, la, lb, ln};
    for (int k = 0; k < 4; ++k) dst[k][0] = (float)src[k].x, dst[k][1] = (float)src[k].y, dst[k][2] = (float)src[k].z;
    jb.larea = (float)pn_length(lc);
    jb.lrad = (float)sc.lights[0].radiance[0];
    jb.width = width, jb.height = height, jb.spr = spr;
    atomic_init(&jb.next_row, 0);
    pthread_mutex_init(&jb.lock, NULL);
    jb.sc = &sc;
    pn_image img = {0};
    if (output) {
        if (pn_image_alloc(&img, width, height, true, &err))
            return fprintf(stderr, "penumbra-embree-baseline: %s\n", err.msg), err.status;
        jb.out = img.rgb, jb.out_var = img.var;
    }

    double w0 = now(CLOCK_MONOTONIC);
    /* As penumbra's render: threads - 1 workers (threads.h's team, started before the set-up
     * above), the caller working too, the window closed when the work is done. */
    pn_team_run(&team, team_work, &jb);
    worker(&jb);
    pn_team_wait(&team);
    double wall = now(CLOCK_MONOTONIC) - w0, cpu = jb.cpu;
    pn_team_end(&team);
    /* The image first: on a write error nothing is reported as measured. */
    if (output && pn_exr_write(output, &img, NULL, 0, &err))
        return fprintf(stderr, "penumbra-embree-baseline: %s\n", err.msg), err.status;
    double samples = (double)width * height * spr;
    printf("{\"samples\": %.0f, \"wall_seconds\": %.6f, \"cpu_seconds\": %.6f, \"samples_per_second\": %.6g, \"mean\": %.6g}\n",
           samples, wall, cpu, samples / wall, jb.sum / ((double)width * height));
    pn_image_free(&img);
    rtcReleaseScene(scene);
    rtcReleaseDevice(dev);
    pn_scene_free(&sc);
    return 0;
}
