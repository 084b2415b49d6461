# Builds the scene of `pbls bench frame` in Blender and renders it with
# Cycles; run by the benchmark as
#
#   blender -b --factory-startup -noaudio -t THREADS --python cycles_frame.py -- \
#       --obj SPHERE.obj --out IMAGE.exr --result RESULT.json --width W --height H \
#       --spp N --max-depth D --threads T --fov DEG --eye X Y Z --target X Y Z \
#       --floor-half F --albedo A
#
# The scene is the one pbls renders from the same files: the sphere mesh
# (vertices and faces read from the OBJ, smooth shaded), a square floor
# quad at y = 0, both diffuse with albedo A, a uniform white environment of
# radiance 1, a pinhole camera with the vertical field of view DEG, the
# path tracer with at most D bounces and no Russian roulette before the
# D-th (Cycles' min_light_bounces), no denoising, no adaptive sampling.
# pbls is y-up; Blender is z-up: (x, y, z) in pbls is (x, -z, y) here.
# RESULT.json gets Cycles' own render time (the call of the render operator,
# scene building excluded) and the settings it used.
import json
import sys
import time

import bpy
from mathutils import Vector


def arg_list():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    out = {}
    i = 0
    while i < len(argv):
        key = argv[i].lstrip("-").replace("-", "_")
        vals = []
        i += 1
        while i < len(argv) and not argv[i].startswith("--"):
            vals.append(argv[i])
            i += 1
        out[key] = vals
    return out


def to_blender(x, y, z):
    return (x, -z, y)


def read_obj(path):
    verts, faces = [], []
    with open(path) as f:
        for line in f:
            p = line.split()
            if not p:
                continue
            if p[0] == "v":
                verts.append(to_blender(float(p[1]), float(p[2]), float(p[3])))
            elif p[0] == "f":
                faces.append([int(t.split("/")[0]) - 1 for t in p[1:]])
    return verts, faces


def diffuse(name, albedo):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nodes = m.node_tree.nodes
    nodes.clear()
    bsdf = nodes.new("ShaderNodeBsdfDiffuse")
    bsdf.inputs["Color"].default_value = (albedo, albedo, albedo, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.0  # Lambertian
    out = nodes.new("ShaderNodeOutputMaterial")
    m.node_tree.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    return m


def main():
    a = arg_list()
    width, height = int(a["width"][0]), int(a["height"][0])
    spp, depth = int(a["spp"][0]), int(a["max_depth"][0])
    albedo = float(a["albedo"][0])
    half = float(a["floor_half"][0])
    eye = [float(v) for v in a["eye"]]
    target = [float(v) for v in a["target"]]

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene

    verts, faces = read_obj(a["obj"][0])
    mesh = bpy.data.meshes.new("sphere")
    mesh.from_pydata(verts, [], faces)
    mesh.update()
    for poly in mesh.polygons:
        poly.use_smooth = True
    sphere = bpy.data.objects.new("sphere", mesh)
    sphere.data.materials.append(diffuse("sphere", albedo))
    scene.collection.objects.link(sphere)

    fverts = [to_blender(-half, 0.0, -half), to_blender(half, 0.0, -half), to_blender(half, 0.0, half),
              to_blender(-half, 0.0, half)]
    fmesh = bpy.data.meshes.new("floor")
    fmesh.from_pydata(fverts, [], [[0, 3, 2, 1]])
    fmesh.update()
    floor = bpy.data.objects.new("floor", fmesh)
    floor.data.materials.append(diffuse("floor", albedo))
    scene.collection.objects.link(floor)

    world = bpy.data.worlds.new("white")
    world.use_nodes = True
    bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    bg.inputs["Strength"].default_value = 1.0
    scene.world = world

    cam_data = bpy.data.cameras.new("camera")
    cam_data.sensor_fit = "VERTICAL"
    cam_data.angle_y = float(a["fov"][0]) * 3.141592653589793 / 180.0
    cam = bpy.data.objects.new("camera", cam_data)
    cam.location = Vector(to_blender(*eye))
    view = Vector(to_blender(*target)) - cam.location
    cam.rotation_euler = view.to_track_quat("-Z", "Y").to_euler()
    scene.collection.objects.link(cam)
    scene.camera = cam

    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    c.samples = spp
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.max_bounces = depth
    c.diffuse_bounces = depth
    c.glossy_bounces = depth
    c.transmission_bounces = depth
    c.transparent_max_bounces = depth
    c.min_light_bounces = depth  # Russian roulette only from the last bounce
    c.min_transparent_bounces = depth
    c.sample_clamp_direct = 0.0
    c.sample_clamp_indirect = 0.0
    c.caustics_reflective = True
    c.caustics_refractive = True
    c.blur_glossy = 0.0
    c.seed = 1
    scene.render.threads_mode = "FIXED"
    scene.render.threads = int(a["threads"][0])
    scene.render.resolution_x = width
    scene.render.resolution_y = height
    scene.render.resolution_percentage = 100
    scene.render.use_persistent_data = False
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.filepath = a["out"][0]

    t0 = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    seconds = time.perf_counter() - t0
    result = {
        "render_seconds": seconds,
        "blender_version": bpy.app.version_string,
        "threads": scene.render.threads,
        "samples": spp,
        "max_bounces": depth,
        "min_light_bounces": depth,
        "triangles": len(faces),
    }
    with open(a["result"][0], "w") as f:
        json.dump(result, f)


main()
