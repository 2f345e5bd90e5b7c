#version 330 core
// Rectangles of one pyramid level, in that level's texel coordinates.
layout(location = 0) in vec2 a_pos;
uniform vec2 u_size;
void main()
{
    gl_Position = vec4(a_pos / u_size * 2.0 - 1.0, 0.0, 1.0);
}
