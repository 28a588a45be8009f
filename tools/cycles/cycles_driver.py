# cycles_driver.py - the Blender-side half of `penumbra export-cycles`: builds the scene that
# PN_SCENE describes (written above this text by the exporter), sets every Cycles setting that
# decides whether Cycles estimates penumbra's quantity (docs/cycles.md), renders one EXR per
# seed and writes meta.json (Blender version, every setting read back, timings).
#
# Run: blender -b --factory-startup --python SCENE.py -- [--out DIR] [--spp N] [--seeds K,...]
#                                                        [--threads T] [--resolution WxH]
import json
import math
import os
import sys
import time

import bpy
from mathutils import Matrix, Vector


def pn_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    a = {"out": os.path.join(os.path.dirname(os.path.abspath(__file__)), "cycles-out"),
         "spp": PN_SCENE["settings"]["samples"], "seeds": [PN_SCENE["settings"]["seed"]],
         "threads": 1, "width": PN_SCENE["film"][0], "height": PN_SCENE["film"][1], "set": []}
    i = 0
    while i < len(argv):
        k, v = argv[i], argv[i + 1] if i + 1 < len(argv) else None
        if v is None:
            raise SystemExit("penumbra cycles script: option %s needs a value" % k)
        if k == "--out":
            a["out"] = os.path.abspath(v)
        elif k == "--spp":
            a["spp"] = int(v)
        elif k == "--seeds":
            a["seeds"] = [int(s) for s in v.split(",")]
        elif k == "--threads":
            a["threads"] = int(v)
        elif k == "--set":
            a["set"].append(v)
        elif k == "--resolution":
            a["width"], a["height"] = (int(t) for t in v.lower().split("x"))
        else:
            raise SystemExit("penumbra cycles script: unknown option %s" % k)
        i += 2
    return a


def pn_frame(m):
    """A 4x4 world matrix from {"origin": o, "x": X, "y": Y, "z": Z} (columns)."""
    o, x, y, z = (Vector(m[k]) for k in ("origin", "x", "y", "z"))
    return Matrix(((x[0], y[0], z[0], o[0]), (x[1], y[1], z[1], o[1]),
                   (x[2], y[2], z[2], o[2]), (0, 0, 0, 1)))


def pn_clear():
    for coll in (bpy.data.objects, bpy.data.meshes, bpy.data.lights, bpy.data.cameras,
                 bpy.data.materials):
        for item in list(coll):
            coll.remove(item)


def pn_diffuse(rgb, name):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    bsdf = nt.nodes.new("ShaderNodeBsdfDiffuse")
    bsdf.inputs["Color"].default_value = (rgb[0], rgb[1], rgb[2], 1.0)
    bsdf.inputs["Roughness"].default_value = 0.0  # > 0 is Oren-Nayar
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    nt.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    return mat


def pn_emitter(rgb, one_sided, name, sample_as_light):
    """Emission of radiance rgb; one-sided: strength x (1 - Backfacing)."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    em = nt.nodes.new("ShaderNodeEmission")
    em.inputs["Color"].default_value = (rgb[0], rgb[1], rgb[2], 1.0)
    em.inputs["Strength"].default_value = 1.0
    if one_sided:
        geo = nt.nodes.new("ShaderNodeNewGeometry")
        inv = nt.nodes.new("ShaderNodeMath")
        inv.operation = "SUBTRACT"
        inv.inputs[0].default_value = 1.0
        nt.links.new(geo.outputs["Backfacing"], inv.inputs[1])
        nt.links.new(inv.outputs["Value"], em.inputs["Strength"])
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    nt.links.new(em.outputs["Emission"], out.inputs["Surface"])
    mat.cycles.sample_as_light = sample_as_light  # False: BSDF sampling only (branch bsdf)
    return mat


def pn_build(scene):
    pn_clear()
    coll = scene.collection
    mats = [pn_diffuse(m, "pn_material_%d" % i) for i, m in enumerate(PN_SCENE["materials"])]
    for i, m in enumerate(PN_SCENE["meshes"]):
        me = bpy.data.meshes.new("pn_mesh_%d" % i)
        me.from_pydata([tuple(p) for p in m["vertices"]], [], [tuple(f) for f in m["faces"]])
        me.validate(clean_customdata=False)
        for poly in me.polygons:
            poly.use_smooth = False  # the geometric normal: flat triangles
        if "material" in m:
            me.materials.append(mats[m["material"]])
        else:
            e = m["emission"]
            me.materials.append(pn_emitter(e["radiance"], not e["two_sided"], "pn_emission_%d" % i,
                                           PN_SCENE["settings"]["branch"] != "bsdf"))
        ob = bpy.data.objects.new("pn_mesh_%d" % i, me)
        ob.visible_camera = m["visible_to_camera"]
        coll.objects.link(ob)
    for i, l in enumerate(PN_SCENE["lamps"]):
        if l.get("type") == "POINT":  # --sphere-as-point: not exact, for measuring
            lt = bpy.data.lights.new("pn_lamp_%d" % i, "POINT")
            lt.shadow_soft_size = l["radius"]
        else:
            lt = bpy.data.lights.new("pn_lamp_%d" % i, "AREA")
            lt.shape = l["shape"]
            lt.size = l["size_x"]
            lt.size_y = l["size_y"]
            lt.spread = math.pi  # 180 deg: smaller values add an angular falloff
        lt.color = l["color"]
        lt.energy = l["energy"]
        lt.use_shadow = True
        lt.cycles.cast_shadow = True
        lt.cycles.use_multiple_importance_sampling = PN_SCENE["settings"]["branch"] != "nee"
        lt.cycles.is_portal = False
        lt.cycles.max_bounces = 1024
        ob = bpy.data.objects.new("pn_lamp_%d" % i, lt)
        ob.matrix_world = pn_frame(l["frame"])
        ob.visible_camera = l["visible_to_camera"]
        coll.objects.link(ob)
    c = PN_SCENE["camera"]
    cam = bpy.data.cameras.new("pn_camera")
    if c["type"] == "ORTHO":
        cam.type = "ORTHO"
        cam.ortho_scale = c["ortho_scale"]
        cam.sensor_fit = "AUTO"
    else:
        cam.type = "PERSP"
        cam.sensor_fit = "VERTICAL"
        cam.angle_y = c["angle_y"]
    cam.shift_x = cam.shift_y = 0.0
    cam.clip_start = c["clip_start"]
    cam.clip_end = c["clip_end"]
    cam.dof.use_dof = False
    ob = bpy.data.objects.new("pn_camera", cam)
    ob.matrix_world = pn_frame(c["frame"])
    coll.objects.link(ob)
    scene.camera = ob
    world = bpy.data.worlds.new("pn_world")
    world.use_nodes = True
    bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (0, 0, 0, 1)
    bg.inputs["Strength"].default_value = 0.0
    scene.world = world


def pn_settings(scene, a):
    """Every setting that could bias or hide the comparison, set explicitly (docs/cycles.md)."""
    st = PN_SCENE["settings"]
    r, cy = scene.render, scene.cycles
    r.engine = "CYCLES"
    cy.device = "CPU"
    cy.feature_set = "SUPPORTED"
    cy.shading_system = False  # SVM, not OSL
    cy.samples = a["spp"]
    cy.use_adaptive_sampling = False
    cy.adaptive_threshold = 0.0
    cy.adaptive_min_samples = 0
    cy.time_limit = 0.0
    cy.use_denoising = False
    cy.use_preview_denoising = False
    cy.max_bounces = 0
    cy.diffuse_bounces = 0
    cy.glossy_bounces = 0
    cy.transmission_bounces = 0
    cy.volume_bounces = 0
    cy.transparent_max_bounces = st["transparent_max_bounces"]
    cy.min_light_bounces = 0
    cy.min_transparent_bounces = 0
    cy.caustics_reflective = False
    cy.caustics_refractive = False
    cy.blur_glossy = 0.0
    cy.light_sampling_threshold = 0.0
    cy.sample_clamp_direct = 0.0
    cy.sample_clamp_indirect = 0.0
    cy.sampling_pattern = st["sampling_pattern"]
    cy.scrambling_distance = 1.0
    cy.auto_scrambling_distance = False
    cy.preview_scrambling_distance = False
    cy.use_animated_seed = False
    cy.sample_offset = 0
    cy.pixel_filter_type = "GAUSSIAN"
    cy.filter_width = 0.01
    cy.film_exposure = 1.0
    cy.film_transparent_glass = False
    cy.use_layer_samples = "IGNORE"
    r.film_transparent = False
    r.use_motion_blur = False
    r.use_border = False
    r.use_persistent_data = True  # the scene is built once for all seeds
    r.use_compositing = False
    r.use_sequencer = False
    r.threads_mode = "FIXED"
    r.threads = a["threads"]
    r.resolution_x, r.resolution_y = a["width"], a["height"]
    r.resolution_percentage = 100
    r.pixel_aspect_x = r.pixel_aspect_y = 1.0
    vs = scene.view_settings
    vs.view_transform = "Standard"
    vs.look = "None"
    vs.exposure = 0.0
    vs.gamma = 1.0
    vs.use_curve_mapping = False
    scene.display_settings.display_device = "sRGB"
    scene.sequencer_colorspace_settings.name = "Linear"
    im = r.image_settings
    im.file_format = "OPEN_EXR"
    im.color_depth = "32"
    im.color_mode = "RGB"
    im.exr_codec = "ZIP"
    im.use_preview = False
    vl = scene.view_layers[0]
    vl.use_pass_combined = True
    vl.samples = 0
    vl.cycles.denoising_store_passes = False


SETTINGS_READBACK = {
    "cycles": ["device", "feature_set", "shading_system", "samples", "use_adaptive_sampling",
               "adaptive_threshold", "adaptive_min_samples", "time_limit", "use_denoising",
               "use_preview_denoising", "max_bounces", "diffuse_bounces", "glossy_bounces",
               "transmission_bounces", "volume_bounces", "transparent_max_bounces",
               "min_light_bounces", "min_transparent_bounces", "caustics_reflective",
               "caustics_refractive", "blur_glossy", "light_sampling_threshold",
               "sample_clamp_direct", "sample_clamp_indirect", "sampling_pattern",
               "scrambling_distance", "auto_scrambling_distance", "use_animated_seed",
               "sample_offset", "pixel_filter_type", "filter_width", "film_exposure",
               "use_layer_samples"],
    "render": ["engine", "film_transparent", "use_persistent_data", "threads_mode", "threads",
               "resolution_x", "resolution_y", "resolution_percentage", "use_compositing"],
    "view_settings": ["view_transform", "look", "exposure", "gamma"],
    "image_settings": ["file_format", "color_depth", "color_mode", "exr_codec"],
}


def pn_readback(scene):
    src = {"cycles": scene.cycles, "render": scene.render, "view_settings": scene.view_settings,
           "image_settings": scene.render.image_settings}
    out = {}
    for group, keys in SETTINGS_READBACK.items():
        for k in keys:
            v = getattr(src[group], k)
            out[group + "." + k] = v if isinstance(v, (bool, int, float, str)) else str(v)
    lamps = [o for o in scene.objects if o.type == "LIGHT"]
    out["lamps"] = [{"name": o.name, "type": o.data.type, "shape": getattr(o.data, "shape", None),
                     "size": getattr(o.data, "size", None), "size_y": getattr(o.data, "size_y", None),
                     "radius": o.data.shadow_soft_size, "energy": o.data.energy,
                     "color": list(o.data.color), "spread": getattr(o.data, "spread", None),
                     "use_mis": o.data.cycles.use_multiple_importance_sampling,
                     "visible_camera": o.visible_camera,
                     "matrix_world": [list(row) for row in o.matrix_world]} for o in lamps]
    out["emission_sample_as_light"] = [m.cycles.sample_as_light for m in bpy.data.materials
                                       if m.name.startswith("pn_emission_")]
    out["world_strength"] = scene.world.node_tree.nodes["Background"].inputs["Strength"].default_value
    return out


def pn_override(scene, spec):
    """--set GROUP.KEY=VALUE (cycles., render., view_settings., lamps.): one setting changed
    after pn_settings, to measure what it does (docs/cycles.md)."""
    import ast
    key, _, text = spec.partition("=")
    group, _, name = key.partition(".")
    value = ast.literal_eval(text)
    if group == "lamps":
        targets = [o.data.cycles if name == "use_multiple_importance_sampling" else o.data
                   for o in scene.objects if o.type == "LIGHT"]
    else:
        targets = [{"cycles": scene.cycles, "render": scene.render,
                    "view_settings": scene.view_settings}[group]]
    for t in targets:
        if not hasattr(t, name):
            raise ValueError("--set %s: no such setting" % key)
        setattr(t, name, value)


def pn_main():
    t_start = time.time()
    a = pn_args()
    os.makedirs(a["out"], exist_ok=True)
    scene = bpy.context.scene
    pn_build(scene)
    pn_settings(scene, a)
    for spec in a["set"]:
        pn_override(scene, spec)
    t_built = time.time()
    renders = []
    for seed in a["seeds"]:
        scene.cycles.seed = seed
        path = os.path.join(a["out"], "seed_%d.exr" % seed)
        scene.render.filepath = path
        t0 = time.time()
        bpy.ops.render.render(write_still=True)
        renders.append({"seed": seed, "file": path, "render_s": time.time() - t0})
    meta = {"blender_version": bpy.app.version_string, "cycles_settings": pn_readback(scene),
            "spp": a["spp"], "threads": a["threads"], "width": a["width"], "height": a["height"],
            "overrides": a["set"], "renders": renders, "build_s": t_built - t_start,
            "render_s": sum(x["render_s"] for x in renders)}
    tmp = os.path.join(a["out"], "meta.json.tmp")
    with open(tmp, "w") as fp:
        json.dump(meta, fp, indent=1, sort_keys=True)
    os.replace(tmp, os.path.join(a["out"], "meta.json"))


try:
    pn_main()
except BaseException as e:  # Blender keeps running after a script error: make it exit non-zero
    sys.stderr.write("penumbra cycles script: %s: %s\n" % (type(e).__name__, e))
    sys.stderr.flush()
    os._exit(1)
