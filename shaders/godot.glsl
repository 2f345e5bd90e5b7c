// The relief as a Godot 3 spatial material (strata export --shader godot):
// render.frag's material() on the MeshInstance's mesh, written in Godot's
// shading language. The engine export puts "shader_type spatial;" and the
// render mode before the search, and this after it (engine/godot.c).
// The mesh's own space is Godot's: y up, the box centred on the origin;
// map space has z up and y where Godot has z, from the box's corner.
uniform bool u_strata_shading = false; // true: strata's own lighting, as strata render draws it
varying vec3 v_map;

void vertex()
{
    v_map = vec3(VERTEX.x + 0.5 * float(u_map.x), VERTEX.z + 0.5 * float(u_map.y), VERTEX.y + 0.5 * u_depth);
}

// sRGB-encoded to linear: Godot encodes what the material emits again
vec3 srgb_to_linear(vec3 c)
{
    return mix(c / 12.92, pow((c + 0.055) / 1.055, vec3(2.4)), step(vec3(0.04045), c));
}

void fragment()
{
    mat4 local_from_map = mat4(vec4(1.0, 0.0, 0.0, 0.0), vec4(0.0, 0.0, 1.0, 0.0), vec4(0.0, 1.0, 0.0, 0.0),
                               vec4(-0.5 * float(u_map.x), -0.5 * u_depth, -0.5 * float(u_map.y), 1.0));
    mat4 mv = INV_CAMERA_MATRIX * (WORLD_MATRIX * local_from_map);
    vec4 centre = PROJECTION_MATRIX[3][3] == 0.0 ? vec4(0.0, 0.0, 0.0, 1.0) : vec4(0.0, 0.0, 1.0, 0.0);
    vec4 pixel;
    float depth;
    vec3 hit, normal, albedo; // hit: Godot 3's fragment() cannot move VERTEX there
    int what = material(v_map, inverse(mv) * centre, mv, PROJECTION_MATRIX, VIEWPORT_SIZE.y, pixel,
                        hit, depth, normal, albedo);
    if (what == 0 || (what == 2 && u_floor == 0))
        discard;
    DEPTH = depth;
    if (u_strata_shading) {
        ALBEDO = vec3(0.0);
        SPECULAR = 0.0;
        ROUGHNESS = 1.0;
        EMISSION = srgb_to_linear(pixel.rgb);
    } else {
        ALBEDO = albedo;
        ROUGHNESS = 0.85;
        NORMAL = normalize(transpose(inverse(mat3(mv))) * normal);
    }
}
