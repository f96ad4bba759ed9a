# Renders a glTF scene with Blender Cycles (CPU) to a linear OpenEXR, for the gold-frame
# comparison in docs/benchmarks.md ("Gold frames"). A benchmark-only tool: Blender is not a
# dependency of the build or the tests.
#
#   blender -b --factory-startup --python scripts/cycles-render.py -- \
#       SCENE.glb OUT.exr WIDTH HEIGHT MAX_SAMPLES NOISE_THRESHOLD MIN_SAMPLES THREADS [SEED]
#
# Cycles' defaults otherwise (clamps, light paths, filter), denoising off (the gold renderer
# does not denoise). Prints one line: the render's wall seconds, excluding start-up and import.
import sys
import time

import bpy
import numpy

# Debian 12's Blender 3.4 glTF importer still uses numpy.bool, which its numpy 1.24 removed.
if not hasattr(numpy, "bool"):
    numpy.bool = bool

args = sys.argv[sys.argv.index("--") + 1:]
scene_path, out_path = args[0], args[1]
width, height, max_samples = int(args[2]), int(args[3]), int(args[4])
threshold, min_samples, threads = float(args[5]), int(args[6]), int(args[7])
seed = int(args[8]) if len(args) > 8 else 0

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=scene_path)
scene = bpy.context.scene
cameras = [o for o in scene.objects if o.type == "CAMERA"]
if not cameras:
    sys.exit("the scene has no camera")
scene.camera = cameras[0]
# glTF has no environment: a black world, as in the gold renderer.
world = bpy.data.worlds.new("black")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
scene.world = world

scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.render.threads_mode = "FIXED"
scene.render.threads = threads
scene.render.resolution_x, scene.render.resolution_y = width, height
scene.render.resolution_percentage = 100
scene.cycles.samples = max_samples
scene.cycles.use_adaptive_sampling = threshold > 0
scene.cycles.adaptive_threshold = threshold
scene.cycles.adaptive_min_samples = min_samples
scene.cycles.use_denoising = False
scene.cycles.seed = seed
scene.render.image_settings.file_format = "OPEN_EXR"
scene.render.image_settings.color_depth = "32"
scene.render.image_settings.color_mode = "RGBA"
scene.render.filepath = out_path

start = time.perf_counter()
bpy.ops.render.render(write_still=True)
print(f"cycles-render: {time.perf_counter() - start:.2f} s")
