"""Imports skinned-layout .glb files into Blender headless and plays every clip on the whole
plant (any layout; tests/layout.rs plays the skinned files, tests/clients.rs the default
ones), printing one JSON line per file behind FLORIGEN_RESULT: the armature's bones, each mesh
object's shape keys, and per clip the world bounds of each mesh object's deformed vertices
(armature and shape keys applied) at the clip's first, middle and last frame (Blender axes,
Z up), with the frame rate. Each clip is played on a fresh import: every object and shape-key
block gets that clip's action (the importer makes one per clip and block), or none if the clip
does not animate it.

    blender -b --factory-startup --python blender_skinned.py -- a.glb b.glb
"""
import json
import sys

import numpy

# Debian's numpy 1.24 removed numpy.bool, which Blender 3.4's glTF importer still calls.
if not hasattr(numpy, "bool"):
    numpy.bool = bool

import bpy  # noqa: E402


def fresh(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    result = bpy.ops.import_scene.gltf(filepath=path)
    if "FINISHED" not in result:
        raise RuntimeError(f"import returned {result}")


def blocks():
    """Every object and shape-key block with animation data."""
    found = []
    for obj in bpy.data.objects:
        for block in (obj, getattr(obj.data, "shape_keys", None)):
            if block is not None and block.animation_data is not None:
                found.append(block)
    return found


def action_for(block, clip):
    """The block's action of that clip: in the NLA track named after it, or the active one."""
    for track in block.animation_data.nla_tracks:
        if track.name == clip and track.strips:
            return track.strips[0].action
    active = block.animation_data.action
    if active is not None and active.name.startswith(clip + "_"):
        return active
    return None


def clips():
    names = set()
    for block in blocks():
        names.update(t.name for t in block.animation_data.nla_tracks)
    return sorted(names)


def mesh_bounds():
    depsgraph = bpy.context.evaluated_depsgraph_get()
    out = {}
    for obj in bpy.data.objects:
        if obj.type != "MESH":
            continue
        evaluated = obj.evaluated_get(depsgraph)
        mesh = evaluated.to_mesh()
        points = [evaluated.matrix_world @ v.co for v in mesh.vertices]
        evaluated.to_mesh_clear()
        if points:
            out[obj.name] = [[min(p[k] for p in points) for k in range(3)],
                             [max(p[k] for p in points) for k in range(3)]]
    return out


def play(clip):
    end = 0.0
    playing = 0
    for block in blocks():
        action = action_for(block, clip)
        for track in block.animation_data.nla_tracks:
            track.mute = True
        block.animation_data.action = action
        if action is not None:
            playing += 1
            end = max(end, action.frame_range[1])
    scene = bpy.context.scene
    frames = [0.0, end / 2, end]
    bounds = []
    for frame in frames:
        scene.frame_set(int(frame), subframe=frame - int(frame))
        bounds.append(mesh_bounds())
    return {"fps": scene.render.fps, "frames": frames, "blocks": playing, "bounds": bounds}


def one(path):
    report = {"file": path, "errors": [], "clips": {}}
    try:
        fresh(path)
        armatures = [o for o in bpy.data.objects if o.type == "ARMATURE"]
        report["bones"] = sorted(b.name for a in armatures for b in a.data.bones)
        report["shape_keys"] = {
            o.name: [k.name for k in o.data.shape_keys.key_blocks]
            for o in bpy.data.objects if o.type == "MESH" and o.data.shape_keys}
        report["skinned"] = sorted(
            o.name for o in bpy.data.objects
            if o.type == "MESH" and any(m.type == "ARMATURE" for m in o.modifiers))
        for clip in clips():
            fresh(path)
            report["clips"][clip] = play(clip)
    except Exception as exc:  # the importer raises on broken files
        report["errors"].append(repr(exc))
    return report


files = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
for f in files:
    print("FLORIGEN_RESULT " + json.dumps(one(f)), flush=True)
