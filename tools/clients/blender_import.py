"""Imports .glb files into Blender headless and prints what Blender made of them, as one JSON
line per file behind the marker FLORIGEN_RESULT, for florigen's client tests:

    blender -b --factory-startup --python blender_import.py -- a.glb b.glb
"""
import json
import sys

import numpy

# Debian's numpy 1.24 removed numpy.bool, which Blender 3.4's glTF importer still calls.
if not hasattr(numpy, "bool"):
    numpy.bool = bool

import bpy  # noqa: E402


def import_one(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    errors = []
    try:
        result = bpy.ops.import_scene.gltf(filepath=path)
        if "FINISHED" not in result:
            errors.append(f"import returned {result}")
    except Exception as exc:  # the importer raises on broken files
        errors.append(repr(exc))
    objects = {}
    for obj in bpy.data.objects:
        keys = []
        if obj.type == "MESH" and obj.data.shape_keys:
            keys = [k.name for k in obj.data.shape_keys.key_blocks]
        tracks = []
        for holder in (obj, getattr(obj.data, "shape_keys", None)):
            if holder is not None and holder.animation_data:
                tracks += [s.action.name for t in holder.animation_data.nla_tracks for s in t.strips if s.action]
                if holder.animation_data.action:
                    tracks.append(holder.animation_data.action.name)
        objects[obj.name] = {"type": obj.type, "shape_keys": keys, "actions": sorted(set(tracks))}
    return {
        "file": path,
        "materials": {m.name: principled_inputs(m) for m in bpy.data.materials},
        "errors": errors,
        "objects": objects,
        "actions": sorted(a.name for a in bpy.data.actions),
        # Skin joints become bones of an armature, not objects.
        "bones": sorted(b.name for o in bpy.data.objects if o.type == "ARMATURE" for b in o.data.bones),
        "images": sorted(i.name for i in bpy.data.images),
    }


# The Principled BSDF inputs that the glTF material extensions map to in Blender 3.4.
REPORTED_INPUTS = ["Roughness", "Transmission", "IOR", "Specular", "Sheen", "Sheen Tint", "Clearcoat", "Clearcoat Roughness", "Normal"]


def principled_inputs(material):
    """Each reported input's value, or "linked" where a node (a texture, a normal map) drives it."""
    if not material.use_nodes:
        return {}
    bsdf = next((n for n in material.node_tree.nodes if n.type == "BSDF_PRINCIPLED"), None)
    if bsdf is None:
        return {}
    found = {}
    for name in REPORTED_INPUTS:
        socket = bsdf.inputs.get(name)
        if socket is None:
            continue
        if socket.is_linked:
            found[name] = "linked"
        elif hasattr(socket, "default_value"):
            value = socket.default_value
            found[name] = float(value) if isinstance(value, float) else None
    return found


files = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
for f in files:
    print("FLORIGEN_RESULT " + json.dumps(import_one(f)), flush=True)
