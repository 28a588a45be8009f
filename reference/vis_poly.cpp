// vis_poly.cpp - exact visibility for polygonal lights and polygonal occluders: the light minus
// the union of shadows with CGAL::Polygon_set_2<Epeck>. Also the C entry point, which hands
// disks to the circle-segment engine (vis_circle.cpp).
//
// Epick (inexact constructions) is not usable for the Booleans (precondition failures and
// segfaults on most points, docs/reference.md "Exactness"); Epick appears here only for
// predicates on double coordinates, which it evaluates exactly.
#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_set_2.h>
#include <CGAL/Polygon_with_holes_2.h>

#include <cstdlib>
#include <exception>
#include <new>

#include "vis_common.hpp"

namespace pn_vis {

typedef CGAL::Polygon_2<EK> EPolygon;
typedef CGAL::Polygon_with_holes_2<EK> EPwh;
typedef CGAL::Polygon_set_2<EK> ESet;

bool push_edge(pn_vis_result *out, const pn_vis_edge &e) {
    if (out->nedges == out->cap) {
        size_t cap = out->cap ? 2 * out->cap : 64;
        void *p = std::realloc(out->edges, cap * sizeof *out->edges);
        if (!p) return false;
        out->edges = static_cast<pn_vis_edge *>(p);
        out->cap = cap;
    }
    out->edges[out->nedges++] = e;
    return true;
}

template <class P2> EPolygon to_epolygon(const std::vector<P2> &v) {
    EPolygon p;
    for (const P2 &q : v) p.push_back(EK::Point_2(q.x(), q.y()));
    return p;
}

static bool push_loop(pn_vis_result *out, const EPolygon &p) {
    size_t n = p.size();
    for (size_t i = 0; i < n; i++) {
        const EK::Point_2 &a = p[i], &b = p[(i + 1) % n];
        pn_vis_edge e = {};
        e.p0[0] = CGAL::to_double(a.x());
        e.p0[1] = CGAL::to_double(a.y());
        e.p1[0] = CGAL::to_double(b.x());
        e.p1[1] = CGAL::to_double(b.y());
        if (!push_edge(out, e)) return false;
    }
    return true;
}

// Polygonal light, polygonal occluders; NT = double (hybrid) or EK::FT (fully exact).
template <class NT>
int poly_visible(const pn_vis_light *L, pn_vec3 x, pn_vec3 n, const pn_vis_occluder *occ, size_t nocc,
                 pn_vis_result *out, pn_error *err) {
    typedef typename Kernel_of<NT>::type K;
    typedef typename K::Point_2 P2;

    std::vector<P2> light;
    if (!clipped_light_hull<NT>(*L, x, n, light)) { // nothing (or a zero-area sliver) above the horizon
        out->status = PN_VIS_EMPTY;
        return 0;
    }
    // The frustum box: the clipped light's bounding box, enlarged by 1/16 of its size.
    NT lo[2] = {light[0].x(), light[0].y()}, hi[2] = {lo[0], lo[1]};
    for (const P2 &p : light) {
        if (p.x() < lo[0]) lo[0] = p.x();
        if (p.x() > hi[0]) hi[0] = p.x();
        if (p.y() < lo[1]) lo[1] = p.y();
        if (p.y() > hi[1]) hi[1] = p.y();
    }
    NT pad = (hi[0] - lo[0] > hi[1] - lo[1] ? hi[0] - lo[0] : hi[1] - lo[1]) / NT(16);
    for (int k = 0; k < 2; k++) lo[k] = lo[k] - pad, hi[k] = hi[k] + pad;

    Projector<NT> P(*L, x);
    std::vector<std::vector<P2>> shadows;
    std::vector<P2> hull;
    for (size_t i = 0; i < nocc; i++) {
        polygon_shadow<NT>(P, occ[i], lo, hi, hull);
        if (hull.empty() || convex_disjoint(light, hull)) continue;
        if (convex_contains(hull, light)) { // umbra: the Boolean would return the empty set
            out->status = PN_VIS_EMPTY;
            return 0;
        }
        shadows.push_back(hull);
    }
    out->nshadows = shadows.size();
    if (shadows.empty()) {
        out->status = PN_VIS_FULL;
        return 0;
    }

    ESet visible(to_epolygon(light));
    if (shadows.size() == 1) {
        visible.difference(to_epolygon(shadows[0]));
    } else {
        std::vector<EPolygon> sp;
        sp.reserve(shadows.size());
        for (const auto &s : shadows) sp.push_back(to_epolygon(s));
        ESet un;
        un.join(sp.begin(), sp.end());
        visible.difference(un);
    }
    std::vector<EPwh> parts;
    visible.polygons_with_holes(std::back_inserter(parts));
    out->status = parts.empty() ? PN_VIS_EMPTY : PN_VIS_EDGES;
    for (const EPwh &pw : parts) {
        bool ok = push_loop(out, pw.outer_boundary());
        for (auto h = pw.holes_begin(); ok && h != pw.holes_end(); ++h) ok = push_loop(out, *h);
        if (!ok) return pn_error_set(err, PN_EXIT_RUNTIME, "reference: out of memory for the visible region");
    }
    return 0;
}

} // namespace pn_vis

extern "C" int pn_vis_visible(const pn_vis_light *light, pn_vec3 x, pn_vec3 n, const pn_vis_occluder *occ,
                              size_t nocc, int flags, pn_vis_result *out, pn_error *err) {
    using namespace pn_vis;
    out->nedges = 0;
    out->nshadows = 0;
    out->status = PN_VIS_FULL;
    try {
        // Output coordinates are rounded from intervals no wider than ~4 ulp (the default, 1e-5,
        // would allow far coarser roundings of exactly computed vertices).
        EK::FT::set_relative_precision_of_to_double(0x1p-50);
        bool disk = light->region == PN_VIS_REGION_DISK;
        for (size_t i = 0; i < nocc && !disk; i++) disk = occ[i].type == PN_VIS_OCC_DISK;
        if (disk) return circle_visible(light, x, n, occ, nocc, flags, out, err);
        if (flags & PN_VIS_EXACT) return poly_visible<EK::FT>(light, x, n, occ, nocc, out, err);
        return poly_visible<double>(light, x, n, occ, nocc, out, err);
    } catch (const std::bad_alloc &) {
        return pn_error_set(err, PN_EXIT_RUNTIME, "reference: out of memory in the exact Boolean operations");
    } catch (const std::exception &e) {
        return pn_error_set(err, PN_EXIT_RUNTIME, "reference: CGAL failure: %s", e.what());
    }
}

extern "C" void pn_vis_result_free(pn_vis_result *r) {
    std::free(r->edges);
    r->edges = nullptr;
    r->nedges = r->cap = 0;
}
