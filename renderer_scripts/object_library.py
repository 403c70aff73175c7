"""The study's objects, built procedurally in bpy or imported from mesh files.

Every object comes out normalized: upright along +z, base at z = 0, centred on the z axis
(bounding-box centre in x, y), height 1. The job scales it to metres. Materials are plain
and neutral (participants are told to ignore colour and texture), with the albedos of real things: a grey
paint of 0.45 (between concrete, ~0.35, and white-ish plastic, ~0.6), a lighter 0.55 for the
rocket's plastic, and aluminium's ~0.7 reflectance for the barrel. A white 0.8 would sit at the
top of the display range wherever the sun hits it. The paint and the plastic have a satin finish
(Principled roughness 0.3, its default specular 0.5: a dielectric's 4 % reflectance), the sheen
painted and moulded objects have; at 0.5 they were nearly matte, and under the soft light of
dusk or overcast a matte grey object shows almost no shape (docs/rendering.md, "Materials").
"""
import math
import os

import bmesh
import bpy
from mathutils import Matrix, Vector

GREY = (0.45, 0.45, 0.45)
LIGHT_GREY = (0.55, 0.55, 0.55)
SATIN = 0.3  # Principled roughness of the paint and the plastic

def _material(name, color, metallic=0.0, roughness=SATIN):
    mat = bpy.data.materials.get(name)
    if mat is None:
        mat = bpy.data.materials.new(name)
        mat.use_nodes = True
        bsdf = mat.node_tree.nodes["Principled BSDF"]
        bsdf.inputs["Base Color"].default_value = (*color, 1.0)
        bsdf.inputs["Metallic"].default_value = metallic
        bsdf.inputs["Roughness"].default_value = roughness
    return mat


def _object_from_bmesh(name, bm, material, smooth=False, sharp_angle=None):
    """With `sharp_angle` (rad), edges whose faces meet at a larger angle stay sharp (auto smooth)."""
    mesh = bpy.data.meshes.new(name)
    bm.to_mesh(mesh)
    bm.free()
    if smooth:
        for p in mesh.polygons:
            p.use_smooth = True
    if sharp_angle is not None:
        mesh.use_auto_smooth = True
        mesh.auto_smooth_angle = sharp_angle
    mesh.materials.append(material)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def _lathe(bm, profile, segments):
    """Surface of revolution about z from (radius, z) points, closed by caps."""
    rings = []
    for r, z in profile:
        ring = [bm.verts.new((r * math.cos(2 * math.pi * k / segments), r * math.sin(2 * math.pi * k / segments), z))
                for k in range(segments)]
        rings.append(ring)
    for a, b in zip(rings, rings[1:]):
        for k in range(segments):
            bm.faces.new((a[k], a[(k + 1) % segments], b[(k + 1) % segments], b[k]))
    bm.faces.new(list(reversed(rings[0])))
    bm.faces.new(rings[-1])


def _box(bm, center, size, matrix=Matrix.Identity(4)):
    geom = bmesh.ops.create_cube(bm, size=1.0)
    verts = geom["verts"]
    bmesh.ops.transform(bm, matrix=matrix @ Matrix.Translation(center) @ Matrix.Diagonal((*size, 1.0)), verts=verts)


def _beam(bm, p0, p1, thickness):
    """A square beam from p0 to p1."""
    p0, p1 = Vector(p0), Vector(p1)
    d = p1 - p0
    rot = d.to_track_quat("Z", "Y").to_matrix().to_4x4()
    m = Matrix.Translation((p0 + p1) / 2) @ rot @ Matrix.Diagonal((thickness, thickness, d.length, 1.0))
    geom = bmesh.ops.create_cube(bm, size=1.0)
    bmesh.ops.transform(bm, matrix=m, verts=geom["verts"])


def build_builtin(name):
    """The built-in object `name`; the catalogue of names and footprints is stimuli/builtin_objects.h."""
    grey = _material("percal_grey", GREY)
    bm = bmesh.new()
    if name == "sphere":
        bmesh.ops.create_uvsphere(bm, u_segments=48, v_segments=24, radius=0.5)
        bmesh.ops.translate(bm, vec=(0, 0, 0.5), verts=bm.verts)
        return _object_from_bmesh(name, bm, grey, smooth=True)
    if name == "cone":
        bmesh.ops.create_cone(bm, cap_ends=True, segments=48, radius1=0.35, radius2=0.0, depth=1.0)
        bmesh.ops.translate(bm, vec=(0, 0, 0.5), verts=bm.verts)
        return _object_from_bmesh(name, bm, grey)
    if name == "square_prism":
        _box(bm, (0, 0, 0.5), (0.35, 0.35, 1.0))
        return _object_from_bmesh(name, bm, grey)
    if name == "metal_barrel":
        # Bulged staves with two hoops, a flat lid; brushed metal.
        profile = [(0.0, 0.0), (0.30, 0.0)] + [(0.30 + 0.04 * math.sin(math.pi * t / 10), t / 10) for t in range(11)]
        profile += [(0.0, 1.0)]
        _lathe(bm, profile[1:-1], 48)
        for z in (0.2, 0.8):
            r = 0.30 + 0.04 * math.sin(math.pi * z) + 0.01
            _lathe(bm, [(r, z - 0.02), (r, z + 0.02)], 48)
        # The staves are smooth, the lid's rim and the hoops' edges sharp (30 degrees). Smoothed
        # across their 90-degree corners, each edge pixel's normal swept from sideways to up and
        # reflected the whole sky: night.exr's street lamps sparkled there (0.53 % of the
        # barrel's pixels off by > 16 levels at the defaults, 0.04 % with sharp edges;
        # docs/rendering.md, "Levers aimed at the barrel's rims").
        metal = _material("percal_metal", (0.7, 0.7, 0.72), metallic=1.0, roughness=0.3)
        return _object_from_bmesh(name, bm, metal, smooth=True, sharp_angle=math.radians(30))
    if name == "toy_rocket":
        body = [(0.12, 0.1), (0.12, 0.7), (0.10, 0.8), (0.06, 0.9), (0.0, 1.0)]
        _lathe(bm, [(0.09, 0.08)] + body[:-1] + [(0.001, 1.0)], 32)
        for k in range(4):
            a = math.pi / 2 * k
            _box(bm, (0.0, 0.0, 0.0), (0.3, 0.02, 0.25),
                 Matrix.Rotation(a, 4, "Z") @ Matrix.Translation((0.15, 0, 0.125)))
        return _object_from_bmesh(name, bm, _material("percal_light_grey", LIGHT_GREY), smooth=False)
    if name == "lattice_tower":
        # Four tapering legs joined by cross braces, a spire on top (an Eiffel-like lattice).
        def half_width(z):
            return 0.28 * (1.0 - z) ** 1.6 + 0.02
        levels = [0.0, 0.12, 0.25, 0.38, 0.5, 0.62, 0.74, 0.86, 0.94]
        corners = [(1, 1), (-1, 1), (-1, -1), (1, -1)]
        for a, b in zip(levels, levels[1:]):
            for i, (sx, sy) in enumerate(corners):
                tx, ty = corners[(i + 1) % 4]
                pa = (sx * half_width(a), sy * half_width(a), a)
                pb = (sx * half_width(b), sy * half_width(b), b)
                _beam(bm, pa, pb, 0.022)
                _beam(bm, pa, (tx * half_width(b), ty * half_width(b), b), 0.01)
                _beam(bm, pb, (tx * half_width(b), ty * half_width(b), b), 0.012)
        _beam(bm, (0, 0, 0.94), (0, 0, 1.0), 0.015)
        return _object_from_bmesh(name, bm, grey)
    raise ValueError(f"unknown built-in object '{name}'")


def import_mesh(path):
    """Imports OBJ / PLY / STL / glTF / GLB and joins the result into one mesh object."""
    if not os.path.isfile(path):
        raise FileNotFoundError(f"mesh file not found: {path}")
    ext = os.path.splitext(path)[1].lower()
    before = set(bpy.data.objects)
    if ext == ".obj":
        bpy.ops.wm.obj_import(filepath=path)
    elif ext == ".ply":
        bpy.ops.import_mesh.ply(filepath=path)
    elif ext == ".stl":
        bpy.ops.import_mesh.stl(filepath=path)
    elif ext in (".gltf", ".glb"):
        # Blender 3.4's glTF importer uses np.bool, which NumPy 1.24 (Debian's) removed.
        import numpy as np
        if "bool" not in np.__dict__:
            np.bool = bool
        bpy.ops.import_scene.gltf(filepath=path)
    else:
        raise ValueError(f"unsupported mesh format '{ext}' (use OBJ, PLY, STL, glTF or GLB): {path}")
    new = [o for o in bpy.data.objects if o not in before and o.type == "MESH"]
    if not new:
        raise ValueError(f"no mesh in {path}")
    # Bake every object's transform into its mesh, then join into one object.
    meshes = []
    for o in new:
        m = o.data.copy()
        m.transform(o.matrix_world)
        meshes.append(m)
    bm = bmesh.new()
    for m in meshes:
        bm.from_mesh(m)
    for o in list(bpy.data.objects):
        if o not in before:
            bpy.data.objects.remove(o)
    has_materials = any(len(m.materials) for m in meshes)
    obj = _object_from_bmesh(os.path.basename(path), bm, _material("percal_grey", GREY))
    if not has_materials:
        for p in obj.data.polygons:
            p.material_index = 0
    return obj


def normalize(obj):
    """Base at z = 0, bounding-box centre on the z axis, height 1."""
    xs = [v.co.x for v in obj.data.vertices]
    ys = [v.co.y for v in obj.data.vertices]
    zs = [v.co.z for v in obj.data.vertices]
    height = max(zs) - min(zs)
    if height <= 0:
        raise ValueError(f"object '{obj.name}' has no height")
    t = Matrix.Translation((-(max(xs) + min(xs)) / 2, -(max(ys) + min(ys)) / 2, -min(zs)))
    obj.data.transform(Matrix.Scale(1.0 / height, 4) @ t)
    obj.data.update()
    return obj

