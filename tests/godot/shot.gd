# test_godot.sh's window on an exported strata project: strata_view.tscn
# with the material's switch set, a magenta cube through the relief where
# $STRATA_CUBE gives one (x0 y0 z0 x1 y1 z1 in map space, heights scaled by
# the depth), strata's camera of `render --camera YAW,PITCH,DIST --look-at
# X,Y,H` where $STRATA_CAMERA gives one (YAW PITCH DIST X Y H), and a
# screenshot into $STRATA_SHOT after a few frames.
extends Node

var frames = 0

func _ready():
	var relief = $Strata/Relief/Box
	relief.get_surface_material(0).set_shader_param("u_strata_shading", OS.get_environment("STRATA_SHADING") == "1")
	var box = OS.get_environment("STRATA_CUBE").split(" ", false)
	if box.size() == 6:
		var size = relief.mesh.size # the map's W, depth, H
		var lo = Vector3(float(box[0]), float(box[1]), float(box[2]))
		var hi = Vector3(float(box[3]), float(box[4]), float(box[5]))
		var cube = MeshInstance.new()
		cube.mesh = CubeMesh.new()
		# map space (x, y, z) is Godot's (x, z, y), from the box's corner
		cube.mesh.size = Vector3(hi.x - lo.x, hi.z - lo.z, hi.y - lo.y)
		var mid = (lo + hi) * 0.5
		cube.translation = Vector3(mid.x - size.x * 0.5, mid.z - size.y * 0.5, mid.y - size.z * 0.5)
		var flat = SpatialMaterial.new()
		flat.flags_unshaded = true
		flat.albedo_color = Color(1, 0, 1)
		cube.material_override = flat
		relief.add_child(cube) # in the relief's own space: a texel a unit

	var view = OS.get_environment("STRATA_CAMERA").split(" ", false)
	if view.size() == 6:
		# strata's camera (st_camera_basis), in map space, then in the scene's
		var size = relief.mesh.size
		var w = size.x
		var h = size.z
		var depth = size.y
		var s = relief.scale.x
		var deg = PI / 180.0
		var yaw = float(view[0]) * deg
		var pitch = float(view[1]) * deg
		var dist = float(view[2]) * max(w, h)
		var c = Vector3(float(view[3]), float(view[4]), float(view[5]) * depth)
		var eye = c + dist * Vector3(cos(pitch) * cos(yaw), cos(pitch) * sin(yaw), sin(pitch))
		var fwd = (c - eye).normalized()
		var right = Vector3(0, 0, 1).cross(fwd).normalized()
		var up = fwd.cross(right)
		var g_eye = s * Vector3(eye.x - w * 0.5, eye.z - depth * 0.5, eye.y - h * 0.5)
		var camera = $Strata/Camera
		camera.transform = Transform(Basis(Vector3(right.x, right.z, right.y), Vector3(up.x, up.z, up.y), -Vector3(fwd.x, fwd.z, fwd.y)), g_eye)
		camera.near = 0.0005

func _process(_delta):
	frames += 1
	if frames == 6:
		var image = get_viewport().get_texture().get_data()
		image.flip_y()
		image.save_png(OS.get_environment("STRATA_SHOT"))
		get_tree().quit()
