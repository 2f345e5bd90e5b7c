#version 330 core
// The still view's samples (frame.c): u_mode 0 adds the sample u_src, in
// linear light (render.frag encodes pow(c, 1 / 2.2)), to the sum u_acc (with
// u_first, to nothing) in a float target; u_mode 1 writes the mean of u_n
// samples of the sum u_src, encoded again.
uniform sampler2D u_src, u_acc;
uniform int u_mode, u_first;
uniform float u_n;
layout(location = 0) out vec4 o;
void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 t = texelFetch(u_src, p, 0);
    if (u_mode == 0) {
        vec4 s = vec4(pow(t.rgb, vec3(2.2)), t.a);
        o = u_first != 0 ? s : texelFetch(u_acc, p, 0) + s;
    } else {
        o = vec4(pow(t.rgb / u_n, vec3(1.0 / 2.2)), t.a / u_n);
    }
}
