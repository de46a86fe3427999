# Loads every imported plant (res://*.glb) in Godot and prints, per file, one line
# "FLORIGEN_RESULT <json>": the node names; every clip with its length, loop flag, track count,
# baked frame times and switch (nearest) tracks; node transforms and blend-shape weights
# sampled at several times per clip; each mesh's material (albedo, texture path, texels).
# tests/godot.rs compares it with the file. Run: xvfb-run -a godot3 --path PROJECT -s res://check.gd
extends SceneTree

# Sample times per clip: t_k = (k + SAMPLE_PHASE) / SAMPLES_PER_CLIP · length, the baked frame
# nearest each, and both ends.
const SAMPLES_PER_CLIP = 10
const SAMPLE_PHASE = 0.37
# Texels read per texture: a TEXEL_GRID × TEXEL_GRID grid of texel centres.
const TEXEL_GRID = 4


func _init():
	for file in _glb_files():
		print("FLORIGEN_RESULT " + to_json(_describe(file)))
	quit()


func _glb_files():
	var files = []
	var dir = Directory.new()
	dir.open("res://")
	dir.list_dir_begin(true, true)
	var name = dir.get_next()
	while name != "":
		if name.ends_with(".glb"):
			files.append(name)
		name = dir.get_next()
	dir.list_dir_end()
	files.sort()
	return files


func _describe(file):
	var packed = load("res://" + file)
	var scene = _place(packed)
	var spatials = _spatials(scene)
	var out = {
		"file": file,
		"scene_root": scene.name,
		"plant_root": scene.get_child(0).name if scene.get_child_count() > 0 else "",
		"nodes": [],
		"materials": {},
		"clips": [],
	}
	for node in spatials:
		out["nodes"].append(node.name)
		if node is MeshInstance:
			out["materials"][node.name] = _material(node)
	# A skin's joints (the stem's) are bones of a Skeleton, not nodes: reported by name, with
	# the dots dropped as from node names (and the underscore Godot puts before a bone name's
	# final number: stem.joint.4 is bone "stem.joint_4").
	for skeleton in _skeletons(spatials):
		for b in range(skeleton.get_bone_count()):
			out["nodes"].append(_bone_name(skeleton, b))
	var clips = []
	var player = _find_player(scene)
	if player != null:
		clips = player.get_animation_list()
	_remove(scene)
	# A fresh instance per clip: a clip drives only its own tracks, and every clip starts from
	# the file's default pose (as in florigen's sampler), not where the previous one ended.
	for clip in clips:
		scene = _place(packed)
		out["clips"].append(_sample_clip(_find_player(scene), clip, _spatials(scene)))
		_remove(scene)
	return out


func _place(packed):
	var scene = packed.instance()
	get_root().add_child(scene)
	return scene


func _remove(scene):
	get_root().remove_child(scene)
	scene.free()


func _spatials(scene):
	var found = []
	_collect(scene, found)
	return found


func _collect(node, into):
	for child in node.get_children():
		if child is Spatial:
			into.append(child)
		_collect(child, into)


func _find_player(node):
	for child in node.get_children():
		if child is AnimationPlayer:
			return child
		var found = _find_player(child)
		if found != null:
			return found
	return null


func _sample_clip(player, clip, spatials):
	var animation = player.get_animation(clip)
	var length = animation.length
	var frames = _frames(animation)
	var times = [0.0]
	for k in range(SAMPLES_PER_CLIP):
		var t = (k + SAMPLE_PHASE) / SAMPLES_PER_CLIP * length
		times.append(t)
		if frames.size() > 0:
			times.append(_nearest(frames, t))
	times.append(length)
	player.assigned_animation = clip
	var samples = []
	for t in times:
		player.seek(t, true)
		samples.append(_pose(t, spatials))
	return {
		"name": clip,
		"length": length,
		"loop": animation.loop,
		"tracks": animation.get_track_count(),
		"frames": frames,
		"nearest": _nearest_tracks(animation),
		"samples": samples,
	}


# The times Godot baked node motion at: the keys of the clip's first transform track (the
# importer resamples every transform track on one grid, animation/fps).
func _frames(animation):
	var frames = []
	for track in range(animation.get_track_count()):
		if animation.track_get_type(track) == Animation.TYPE_TRANSFORM:
			for k in range(animation.track_get_key_count(track)):
				frames.append(animation.track_get_key_time(track, k))
			break
	return frames


# The nodes whose transform track holds its keys without interpolating (post_import.gd).
func _nearest_tracks(animation):
	var nodes = []
	for track in range(animation.get_track_count()):
		if animation.track_get_type(track) == Animation.TYPE_TRANSFORM \
				and animation.track_get_interpolation_type(track) == Animation.INTERPOLATION_NEAREST:
			var path = animation.track_get_path(track)
			nodes.append(path.get_name(path.get_name_count() - 1))
	return nodes


func _nearest(frames, t):
	var best = frames[0]
	for f in frames:
		if abs(f - t) < abs(best - t):
			best = f
	return best


func _skeletons(spatials):
	var found = []
	for node in spatials:
		if node is Skeleton:
			found.append(node)
	return found


func _bone_name(skeleton, b):
	return skeleton.get_bone_name(b).replace(".", "").replace("_", "")


func _flat(g):
	return [
		g.origin.x, g.origin.y, g.origin.z,
		g.basis.x.x, g.basis.x.y, g.basis.x.z,
		g.basis.y.x, g.basis.y.y, g.basis.y.z,
		g.basis.z.x, g.basis.z.y, g.basis.z.z,
	]


# World transforms (the scene root sits at the origin; a bone's is its skeleton's times its
# global pose) and blend-shape weights at time t.
func _pose(t, spatials):
	var transforms = {}
	var weights = {}
	for skeleton in _skeletons(spatials):
		for b in range(skeleton.get_bone_count()):
			var g = skeleton.global_transform * skeleton.get_bone_global_pose(b)
			transforms[_bone_name(skeleton, b)] = _flat(g)
	for node in spatials:
		transforms[node.name] = _flat(node.global_transform)
		if node is MeshInstance and node.mesh != null:
			var w = []
			for i in range(node.mesh.get_blend_shape_count()):
				w.append(node.get("blend_shapes/" + node.mesh.get_blend_shape_name(i)))
			if w.size() > 0:
				weights[node.name] = w
	return {"t": t, "transforms": transforms, "weights": weights}


func _material(node):
	var material = node.get_surface_material(0)
	if material == null and node.mesh != null:
		material = node.mesh.surface_get_material(0)
	if material == null:
		return {}
	var out = {"path": material.resource_path, "name": material.resource_name}
	if material is SpatialMaterial:
		var c = material.albedo_color
		out["albedo"] = [c.r, c.g, c.b, c.a]
		var texture = material.albedo_texture
		if texture != null:
			out["texture_path"] = texture.resource_path
			out["texture_name"] = texture.resource_name
			out["texels"] = _texels(texture.get_data())
	return out


# Texel colours (0–1, as stored) at the centres of a TEXEL_GRID × TEXEL_GRID grid.
func _texels(image):
	if image == null:
		return []
	if image.is_compressed():
		image.decompress()
	image.lock()
	var texels = []
	for j in range(TEXEL_GRID):
		for i in range(TEXEL_GRID):
			var x = int((i + 0.5) / TEXEL_GRID * image.get_width())
			var y = int((j + 0.5) / TEXEL_GRID * image.get_height())
			var c = image.get_pixel(x, y)
			texels.append([x, y, c.r, c.g, c.b])
	image.unlock()
	return texels
