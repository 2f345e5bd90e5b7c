#version 330 core
// The editor's panel: flat triangles in window pixels, top-left origin.
layout(location = 0) in vec2 a_pos;
layout(location = 1) in vec4 a_color;
uniform vec2 u_win;
out vec4 v_color;
void main()
{
    gl_Position = vec4(a_pos.x / u_win.x * 2.0 - 1.0, 1.0 - a_pos.y / u_win.y * 2.0, 0.0, 1.0);
    v_color = a_color;
}
