#version 330 core
// The relief as a material on a mesh (strata export --shader glsl): any
// mesh that encloses the relief volume, the box [0,W] x [0,H] x [0,u_depth]
// of map space, placed in the world by u_model. render.frag with ST_MESH
// searches the eye's ray through each fragment.
layout(location = 0) in vec3 a_pos; // map space: x, y in texels, z = height * u_depth
uniform mat4 u_model, u_view_matrix, u_projection;
uniform int u_box;   // 1: draw the map's own box (36 vertices, no attribute), 0: a_pos
uniform ivec2 u_map; // W, H
uniform float u_depth;
out vec3 v_map;
flat out vec4 v_eye; // the eye in map space (w = 1), or toward it (w = 0, orthographic)

// Corner i (0..7) of the box: bit 0 x, bit 1 y, bit 2 z.
vec3 corner(int i)
{
    return vec3((i & 1) != 0 ? float(u_map.x) : 0.0, (i & 2) != 0 ? float(u_map.y) : 0.0,
                (i & 4) != 0 ? u_depth : 0.0);
}

void main()
{
    // two triangles a face, counter-clockwise seen from outside in map
    // space's x, y, z: -z, +z, -y, +y, -x, +x
    const int faces[36] = int[36](0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 1, 5, 0, 5, 4,
                                  2, 6, 7, 2, 7, 3, 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5);
    vec3 pos = u_box != 0 ? corner(faces[gl_VertexID % 36]) : a_pos;
    mat4 mv = u_view_matrix * u_model;
    // the eye: the centre of the projection (the origin of view space, or a
    // point at infinity behind the view for an orthographic projection)
    vec4 centre = u_projection[3][3] == 0.0 ? vec4(0.0, 0.0, 0.0, 1.0) : vec4(0.0, 0.0, 1.0, 0.0);
    v_eye = inverse(mv) * centre;
    v_map = pos;
    gl_Position = u_projection * (mv * vec4(pos, 1.0));
}
