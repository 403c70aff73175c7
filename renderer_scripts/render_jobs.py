"""Renders a list of percal jobs in one Blender process (Cycles, CPU, persistent data).

  blender -b --factory-startup --python renderer_scripts/render_jobs.py -- JOBS.json

JOBS.json is written by percal (stimuli/render_job.h; format in docs/formats.md). All camera
math is done by percal: this script applies the given matrices, FoV and border verbatim.
Per job it prints `PERCAL_DONE <id>` or `PERCAL_FAILED <id> <reason>` on stdout; each
output EXR is written under a temporary name and renamed, so a file that exists is complete.
"""
import json
import math
import os
import sys
import time
import traceback

import bpy
from mathutils import Matrix

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import object_library  # noqa: E402


class SceneCache:
    """Keeps objects, images and materials alive between jobs (persistent data)."""

    def __init__(self):
        self.objects = {}
        self.job_object = None  # the current job's object, if any
        self.markers = []
        self.images = {}
        scene = bpy.context.scene
        for o in list(scene.objects):
            bpy.data.objects.remove(o)
        scene.render.engine = "CYCLES"
        scene.cycles.device = "CPU"
        scene.cycles.use_denoising = False  # Debian's Blender has no OpenImageDenoise
        scene.cycles.use_adaptive_sampling = True
        scene.render.film_transparent = True
        scene.render.use_persistent_data = True
        scene.render.resolution_percentage = 100
        scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0
        scene.render.use_compositing = False
        scene.render.use_sequencer = False
        scene.display_settings.display_device = "sRGB"
        scene.view_settings.view_transform = "Standard"
        scene.view_settings.look = "None"
        scene.view_settings.exposure = 0.0
        scene.view_settings.gamma = 1.0
        settings = scene.render.image_settings
        settings.file_format = "OPEN_EXR_MULTILAYER"
        settings.color_depth = "32"
        settings.exr_codec = "ZIP"
        settings.color_mode = "RGBA"
        layer = scene.view_layers[0]
        layer.cycles.use_pass_shadow_catcher = True
        layer.cycles.use_denoising = False
        cam_data = bpy.data.cameras.new("percal_camera")
        self.camera = bpy.data.objects.new("percal_camera", cam_data)
        scene.collection.objects.link(self.camera)
        scene.camera = self.camera
        ground_mesh = bpy.data.meshes.new("percal_ground")
        s = 500.0
        ground_mesh.from_pydata([(-s, -s, 0), (s, -s, 0), (s, s, 0), (-s, s, 0)], [], [(0, 1, 2, 3)])
        self.ground = bpy.data.objects.new("percal_ground", ground_mesh)
        self.ground.is_shadow_catcher = True
        # The ground's own diffuse albedo (percal's ground_albedo.h): the plane bounces light onto
        # the object as the photographed ground would.
        self.ground_material = bpy.data.materials.new("percal_ground")
        self.ground_material.use_nodes = True
        gnt = self.ground_material.node_tree
        gnt.nodes.clear()
        self.ground_diffuse = gnt.nodes.new("ShaderNodeBsdfDiffuse")
        gnt.links.new(self.ground_diffuse.outputs["BSDF"], gnt.nodes.new("ShaderNodeOutputMaterial").inputs["Surface"])
        ground_mesh.materials.append(self.ground_material)
        scene.collection.objects.link(self.ground)
        world = bpy.data.worlds.new("percal_world")
        scene.world = world
        world.use_nodes = True
        nt = world.node_tree
        nt.nodes.clear()
        self.background = nt.nodes.new("ShaderNodeBackground")
        self.env = nt.nodes.new("ShaderNodeTexEnvironment")
        self.mapping = nt.nodes.new("ShaderNodeMapping")
        coords = nt.nodes.new("ShaderNodeTexCoord")
        out = nt.nodes.new("ShaderNodeOutputWorld")
        nt.links.new(coords.outputs["Generated"], self.mapping.inputs["Vector"])
        nt.links.new(self.mapping.outputs["Vector"], self.env.inputs["Vector"])
        nt.links.new(self.background.outputs["Background"], out.inputs["Surface"])
        self.world_tree = nt
        self.last_environment = None
        # The environment's importance map: a fixed, modest resolution keeps its (single-threaded)
        # build short; the panoramas' sun still gets sampled well at 512 x 256.
        world.cycles.sampling_method = "MANUAL"
        world.cycles.sample_map_resolution = 512

    def set_map_resolution(self, resolution):
        # Changing it rebuilds the importance map: only when it changes.
        world = bpy.context.scene.world
        if world.cycles.sample_map_resolution != resolution:
            world.cycles.sample_map_resolution = resolution

    def object(self, spec):
        key = spec.get("mesh") or spec["name"]
        if key not in self.objects:
            if spec.get("mesh"):
                obj = object_library.import_mesh(spec["mesh"])
            else:
                obj = object_library.build_builtin(spec["name"])
            self.objects[key] = object_library.normalize(obj)
        return self.objects[key]

    def set_environment(self, env):
        # Touching the world makes Cycles rebuild its importance map: skip when unchanged.
        if env == self.last_environment:
            return
        self.last_environment = dict(env)
        nt = self.world_tree
        for link in list(self.background.inputs["Color"].links):
            nt.links.remove(link)
        if env.get("panorama"):
            path = env["panorama"]
            if not os.path.isfile(path):
                raise FileNotFoundError(f"panorama not found: {path}")
            if path not in self.images:
                img = bpy.data.images.load(path, check_existing=True)
                if not path.lower().endswith((".exr", ".hdr")):
                    img.colorspace_settings.name = "sRGB"
                self.images[path] = img
            self.env.image = self.images[path]
            self.env.interpolation = "Linear"
            self.mapping.inputs["Rotation"].default_value = (0.0, 0.0, env.get("rotation_z_rad", 0.0))
            nt.links.new(self.env.outputs["Color"], self.background.inputs["Color"])
        else:
            c = env.get("color", [0.0, 0.0, 0.0])
            self.background.inputs["Color"].default_value = (c[0], c[1], c[2], 1.0)
        self.background.inputs["Strength"].default_value = env.get("strength", 1.0)

    def set_markers(self, markers):
        for o in self.markers:
            bpy.data.objects.remove(o)
        self.markers = []
        if not markers:
            return
        mat = bpy.data.materials.get("percal_marker")
        if mat is None:
            mat = bpy.data.materials.new("percal_marker")
            mat.use_nodes = True
            nodes = mat.node_tree.nodes
            nodes.clear()
            emit = nodes.new("ShaderNodeEmission")
            emit.inputs["Strength"].default_value = 1.0
            out = nodes.new("ShaderNodeOutputMaterial")
            mat.node_tree.links.new(emit.outputs["Emission"], out.inputs["Surface"])
        import bmesh
        for i, m in enumerate(markers):
            bm = bmesh.new()
            bmesh.ops.create_icosphere(bm, subdivisions=3, radius=m["radius"])
            mesh = bpy.data.meshes.new(f"percal_marker_{i}")
            bm.to_mesh(mesh)
            bm.free()
            mesh.materials.append(mat)
            o = bpy.data.objects.new(mesh.name, mesh)
            o.location = m["position"]
            bpy.context.scene.collection.objects.link(o)
            self.markers.append(o)


def apply_camera(cache, job):
    scene = bpy.context.scene
    cam = cache.camera
    data = cam.data
    spec = job["camera"]
    m = job["world_from_blender_camera"]
    cam.matrix_world = Matrix([m[0], m[1], m[2], m[3]])
    data.clip_start = 0.01
    data.clip_end = 1000.0
    data.shift_x = data.shift_y = 0.0
    if spec["type"] == "perspective":
        data.type = "PERSP"
        data.sensor_fit = "HORIZONTAL"
        data.lens_unit = "FOV"
        data.angle = spec["hfov_rad"]
    elif spec["type"] == "equirectangular":
        data.type = "PANO"
        data.cycles.panorama_type = "EQUIRECTANGULAR"
        data.cycles.longitude_min = spec["longitude_min_rad"]
        data.cycles.longitude_max = spec["longitude_max_rad"]
        data.cycles.latitude_min = spec["latitude_min_rad"]
        data.cycles.latitude_max = spec["latitude_max_rad"]
    else:
        raise ValueError(f"unknown camera type {spec['type']}")
    scene.render.resolution_x = job["width"]
    scene.render.resolution_y = job["height"]
    set_region(scene, job.get("border_px"), job["width"], job["height"])


def set_region(scene, border, w, h, more_note="", scale=1):
    """Renders only `border` ([x0, y0, x1, y1] pixels of the w x h frame, origin top-left,
    multiples of `scale`; None: the full frame) at 1 / `scale` of the resolution, and records it
    in the EXR header's Note, so the file says which pixels were rendered (`more_note` is
    appended: the rectangle a detail pass replaces; then " scale N" when N > 1)."""
    scene.render.use_stamp_note = True
    scene.render.resolution_percentage = 100 // scale
    if scale > 1:
        more_note = ("%s scale %d" % (more_note, scale)).strip()
    if border:
        x0, y0, x1, y1 = border
        sw, sh = w // scale, h // scale
        # Blender's border is bottom-up fractions, and Blender truncates fraction * size to whole
        # pixels: half a pixel in keeps float rounding from dropping an edge row or column.
        scene.render.use_border = True
        scene.render.use_crop_to_border = False
        scene.render.border_min_x = max(0.0, (x0 // scale + 0.5) / sw)
        scene.render.border_max_x = min(1.0, (x1 // scale + 0.5) / sw)
        scene.render.border_min_y = max(0.0, (sh - y1 // scale + 0.5) / sh)
        scene.render.border_max_y = min(1.0, (sh - y0 // scale + 0.5) / sh)
        scene.render.stamp_note_text = ("percal_region %d %d %d %d %s" % (x0, y0, x1, y1, more_note)).strip()
    else:
        scene.render.use_border = False
        scene.render.stamp_note_text = ("percal_region 0 0 %d %d %s" % (w, h, more_note)).strip()


def apply_object(cache, job):
    for o in cache.objects.values():
        o.hide_render = True
    spec = job.get("object")
    cache.job_object = None
    if not spec:
        return
    obj = cache.job_object = cache.object(spec)
    obj.hide_render = False
    obj.visible_camera = True
    s = spec["height_m"]
    tilt = Matrix.Rotation(spec.get("tilt_rad", 0.0), 4, "X")
    obj.matrix_world = (Matrix.Translation(spec["location"]) @ Matrix.Rotation(spec.get("rotation_z_rad", 0.0), 4, "Z")
                        @ tilt @ Matrix.Scale(s, 4))


class PhaseTimer:
    """Wall time per phase of a job, printed as `PERCAL_TIMING <id> phase=seconds ...` (the
    driver ignores these lines; bench_render reads them from the log)."""

    def __init__(self):
        self.t = time.perf_counter()
        self.phases = []

    def lap(self, name):
        now = time.perf_counter()
        self.phases.append((name, now - self.t))
        self.t = now

    def report(self, job_id):
        print("PERCAL_TIMING " + job_id + " " + " ".join(f"{n}={s:.3f}" for n, s in self.phases), flush=True)


def render_job(cache, job, timer):
    scene = bpy.context.scene
    scene.cycles.samples = int(job.get("samples", 64))
    scene.cycles.use_adaptive_sampling = bool(job.get("adaptive_sampling", True))
    scene.cycles.adaptive_threshold = float(job.get("adaptive_threshold", 0.01))
    scene.cycles.adaptive_min_samples = int(job.get("adaptive_min_samples", 0))
    scene.cycles.seed = int(job.get("seed", 0))
    scene.cycles.use_animated_seed = False
    scene.cycles.max_bounces = int(job.get("max_bounces", 8))
    # Radiance clamps per sample (0: off), in the panorama's linear units.
    scene.cycles.sample_clamp_direct = float(job.get("clamp_direct", 0.0))
    scene.cycles.sample_clamp_indirect = float(job.get("clamp_indirect", 10.0))
    scene.cycles.blur_glossy = float(job.get("filter_glossy", 1.0))
    scene.cycles.filter_width = float(job.get("filter_width", 1.5))
    scene.cycles.light_sampling_threshold = float(job.get("light_threshold", 0.01))
    cache.set_map_resolution(int(job.get("world_map_resolution", 512)))
    scene.cycles.caustics_reflective = False
    scene.cycles.caustics_refractive = False
    threads = int(job.get("threads", 0))
    scene.render.threads_mode = "FIXED" if threads > 0 else "AUTO"
    if threads > 0:
        scene.render.threads = threads
    cache.ground.hide_render = not job.get("ground", True)
    albedo = float(job.get("ground_albedo", 0.8))
    if abs(cache.ground_diffuse.inputs["Color"].default_value[0] - albedo) > 1e-6:  # touch the shader only on a change
        cache.ground_diffuse.inputs["Color"].default_value = (albedo, albedo, albedo, 1.0)
    cache.ground.visible_camera = True
    scene.render.film_transparent = bool(job.get("film_transparent", True))
    cache.set_environment(job.get("environment", {}))
    cache.set_markers(job.get("markers", []))
    apply_camera(cache, job)
    apply_object(cache, job)
    timer.lap("scene_setup")
    out = job["output"]
    detail = job.get("detail_px")
    if detail:
        # Two passes (percal's render_layers.h, DETAIL PASS). First the object's rectangle with
        # all the samples and the ground hidden from the camera, so its ground pixels cost next
        # to nothing; then the region with base_samples at 1 / base_scale of the resolution and
        # the object hidden from the camera, so the ground's Shadow Catcher is whole right up to
        # (and behind) the silhouette. Hidden from the camera only: the object still casts its
        # shadow, and the ground still occludes and lights the object.
        # The detail file is written first: the region file's existence marks the job done.
        # No object pixel may stop before the region's sample count.
        base = int(job["base_samples"])
        min_samples = scene.cycles.adaptive_min_samples
        scene.cycles.adaptive_min_samples = max(min_samples, base)
        set_region(scene, detail, job["width"], job["height"])
        cache.ground.visible_camera = False
        render_to(scene, out + ".detail.exr")
        cache.ground.visible_camera = True
        timer.lap("render_detail")
        scene.cycles.adaptive_min_samples = min_samples
        scene.cycles.samples = base
        set_region(scene, job.get("border_px"), job["width"], job["height"], "detail %d %d %d %d" % tuple(detail),
                   int(job.get("base_scale", 1)))
        if cache.job_object:
            cache.job_object.visible_camera = False
    render_to(scene, out, timer)


def render_to(scene, out, timer=None):
    """Renders and writes the EXR under a temporary name, then renames it."""
    tmp = out + ".partial.exr"
    bpy.ops.render.render()
    if timer:
        timer.lap("render")  # Cycles' sync / sampling split is in the EXR header (cycles.*_time)
    bpy.data.images["Render Result"].save_render(tmp, scene=scene)
    if not os.path.isfile(tmp):
        raise RuntimeError("Blender wrote no image")
    os.replace(tmp, out)
    if timer:
        timer.lap("write_exr")


def seconds_since_process_start():
    """Blender's own start-up (before this script runs), from /proc."""
    with open("/proc/self/stat") as f:
        start_ticks = int(f.read().rsplit(")", 1)[1].split()[19])
    with open("/proc/uptime") as f:
        uptime = float(f.read().split()[0])
    return uptime - start_ticks / os.sysconf("SC_CLK_TCK")


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    if len(argv) != 1:
        print("usage: blender -b --factory-startup --python render_jobs.py -- JOBS.json", file=sys.stderr)
        sys.exit(2)
    with open(argv[0]) as f:
        jobs = json.load(f)["jobs"]
    print(f"PERCAL_TIMING startup blender_start={seconds_since_process_start():.3f}", flush=True)
    cache = SceneCache()
    for job in jobs:
        timer = PhaseTimer()
        try:
            render_job(cache, job, timer)
            timer.report(job["id"])
            print(f"PERCAL_DONE {job['id']}", flush=True)
        except Exception as e:  # one bad job must not stop the others; percal reports it
            traceback.print_exc()
            reason = str(e).replace("\n", " ")
            print(f"PERCAL_FAILED {job['id']} {reason}", flush=True)
    sys.exit(0)


main()
