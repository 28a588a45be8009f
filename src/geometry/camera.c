/* camera.c - the camera frame from which primary rays are made (see camera.h). */
#include "penumbra/geometry/camera.h"

void pn_camera_frame_init(pn_camera_frame *f, const pn_camera *cam, const pn_film *film) {
    f->type = cam->type;
    f->eye = cam->eye;
    f->forward = pn_normalize(pn_sub(cam->look_at, cam->eye));
    f->right = pn_normalize(pn_cross(f->forward, cam->up));
    f->up = pn_cross(f->right, f->forward);
    f->width = film->width;
    f->height = film->height;
    if (cam->type == PN_CAMERA_ORTHOGRAPHIC) {
        f->half_w = 0.5 * cam->width;
        f->half_h = 0.5 * cam->height;
    } else {
        double t = tan(0.5 * cam->fov_y * PN_PI / 180.0);
        f->half_h = t;
        f->half_w = t * (double)film->width / (double)film->height;
    }
}
