#version 330 core
// The pinned trace (docs/DESIGN.md section 7): ray (i,j) of the grid starts at
// ((i+0.5)W/gw, (j+0.5)H/gh, S), S the start height. Output: x, y, h of the
// hit (-1 on a miss) and the iterations (negative when the cap stopped the ray).
uniform ivec2 u_grid; // gw, gh
uniform float u_start; // S
layout(location = 0) out vec4 o;

void main()
{
    ivec2 ij = ivec2(gl_FragCoord.xy);
    vec3 org = vec3((float(ij.x) + 0.5) * float(u_map.x) / float(u_grid.x),
                    (float(ij.y) + 0.5) * float(u_map.y) / float(u_grid.y), u_start);
    int iters = 0, fetches = 0;
    bool capped = false;
    float t = search(org, u_dir, INF, iters, capped, fetches);
    if (t < 0.0)
        o = vec4(-1.0, -1.0, -1.0, capped ? -float(iters) : float(iters));
    else
        o = vec4(org.x + t * u_dir.x, org.y + t * u_dir.y, org.z + t * u_dir.z, float(iters));
}
