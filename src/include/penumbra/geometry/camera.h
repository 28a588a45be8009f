/* camera.h - primary rays and the pixel mapping (docs/scene-format.md "Camera").
 *
 * Pixel (i, j): column i to the right, row j = 0 at the TOP. A film position (px, py) in pixel
 * units has the pixel centre at (i + 0.5, j + 0.5); the ray for it passes through the point
 * (px / W, py / H) of the view rectangle measured from its top-left corner. The reference, the
 * POV-Ray exporter and external images all rely on this mapping. */
#ifndef PN_CAMERA_H
#define PN_CAMERA_H

#include "penumbra/scene/scene.h"

typedef struct pn_camera_frame {
    pn_camera_type type;
    pn_vec3 eye, forward, right, up; /* orthonormal; right = forward x up_hint */
    double half_w, half_h;           /* ortho: half view size; perspective: tan(fov/2)*aspect, tan(fov/2) */
    int width, height;               /* film */
} pn_camera_frame;

void pn_camera_frame_init(pn_camera_frame *f, const pn_camera *cam, const pn_film *film);
/* The ray through film position (px, py) in pixel units; dir is unit length. Inline, so a loop
 * over a row of film positions vectorises (eye_rows.h). */
static inline void pn_camera_ray(const pn_camera_frame *f, double px, double py, pn_vec3 *org, pn_vec3 *dir) {
    /* (sx, sy) in [-1, 1]: -1 at the left / bottom edge of the view. Row 0 is the top. */
    double sx = 2.0 * px / f->width - 1.0;
    double sy = 1.0 - 2.0 * py / f->height;
    pn_vec3 offset = pn_add(pn_scale(f->right, sx * f->half_w), pn_scale(f->up, sy * f->half_h));
    if (f->type == PN_CAMERA_ORTHOGRAPHIC) {
        *org = pn_add(f->eye, offset);
        *dir = f->forward;
    } else {
        *org = f->eye;
        *dir = pn_normalize(pn_add(f->forward, offset));
    }
}

#endif
