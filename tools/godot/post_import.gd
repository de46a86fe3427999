# Runs on every imported .glb (the project's importer default "nodes/custom_script").
# - Godot's glTF importer loops any clip whose name starts or ends with "loop" or "cycle", so
#   florigen's one-shot `lifecycle` would loop. No florigen clip is meant to loop: looping off.
# - The importer resamples node motion at animation/fps and interpolates linearly between
#   frames, so a STEP scale swap (the season-stage leaves) would become a one-frame ramp that
#   shows two stages half-scaled. A track that only switches a node on and off (every scale
#   component 0 or 1, position and rotation fixed) is set to nearest interpolation instead.
tool
extends EditorScenePostImport


func post_import(scene):
	for player in _players(scene):
		for clip in player.get_animation_list():
			var animation = player.get_animation(clip)
			animation.loop = false
			for track in range(animation.get_track_count()):
				if _is_switch(animation, track):
					animation.track_set_interpolation_type(track, Animation.INTERPOLATION_NEAREST)
	return scene


func _is_switch(animation, track):
	if animation.track_get_type(track) != Animation.TYPE_TRANSFORM:
		return false
	var count = animation.track_get_key_count(track)
	if count < 2:
		return false
	# A transform key's value is {"location", "rotation", "scale"}.
	# A track whose keys are all the same (a joint held still in calm air) switches nothing.
	var first = animation.track_get_key_value(track, 0)
	var switches = false
	for k in range(count):
		var key = animation.track_get_key_value(track, k)
		if key["location"] != first["location"] or key["rotation"] != first["rotation"]:
			return false
		for c in [key["scale"].x, key["scale"].y, key["scale"].z]:
			if c != 0.0 and c != 1.0:
				return false
		if key["scale"] != first["scale"]:
			switches = true
	return switches


func _players(node):
	var found = []
	if node is AnimationPlayer:
		found.append(node)
	for child in node.get_children():
		found += _players(child)
	return found
