// The viewer's 3D pass: lit meshes, unlit lines, a floor grid and a sky gradient.
// Colours arrive linear; egui's framebuffer is not sRGB, so the fragment stages encode.

struct Globals {
    view_proj: mat4x4<f32>,
    // The object's frame to world (a rotation and a translation): its mesh stays on the GPU
    // in its own frame for a whole motion.
    object_model: mat4x4<f32>,
    eye: vec4<f32>,
    // Direction toward the key light (xyz).
    light: vec4<f32>,
    // x: 1 when the target format is sRGB (the hardware encodes), 0 otherwise.
    options: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

@vertex
fn vs_scene(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = globals.view_proj * vec4<f32>(v.position, 1.0);
    out.world = v.position;
    out.normal = v.normal;
    out.color = v.color;
    return out;
}

@vertex
fn vs_object(v: VertexIn) -> VertexOut {
    let world = globals.object_model * vec4<f32>(v.position, 1.0);
    var out: VertexOut;
    out.clip = globals.view_proj * world;
    out.world = world.xyz;
    // A rigid motion turns normals as it turns directions.
    out.normal = (globals.object_model * vec4<f32>(v.normal, 0.0)).xyz;
    out.color = v.color;
    return out;
}

// The sRGB transfer function, with the power 1/2.4 replaced by a fit on three nested square
// roots: the software rasterizer turns pow into a log and an exp per channel and pixel, which
// was a visible share of a frame, while the fit stays within 0.4 of one 8-bit step of the
// exact curve over [0, 1].
fn encode(linear: vec3<f32>) -> vec3<f32> {
    let c = clamp(linear, vec3<f32>(0.0), vec3<f32>(1.0));
    if globals.options.x > 0.5 {
        return c;
    }
    let s1 = sqrt(c);
    let s2 = sqrt(s1);
    let s3 = sqrt(s2);
    let high = 0.585122381 * s1 + 0.783140355 * s2 - 0.368262736 * s3;
    return select(high, c * 12.92, c <= vec3<f32>(0.0031308));
}

fn square(x: f32) -> f32 {
    return x * x;
}

@fragment
fn fs_lit(in: VertexOut) -> @location(0) vec4<f32> {
    let to_eye = normalize(globals.eye.xyz - in.world);
    var n = normalize(in.normal);
    // Two-sided: the inside of a hand seen through a gap is lit like its outside.
    if dot(n, to_eye) < 0.0 {
        n = -n;
    }
    let key = normalize(globals.light.xyz);
    let fill = normalize(vec3<f32>(-key.x, 0.3, -key.z));
    let sky = vec3<f32>(0.62, 0.68, 0.78);
    let ground = vec3<f32>(0.22, 0.2, 0.18);
    let ambient = mix(ground, sky, 0.5 + 0.5 * n.y);
    let diffuse = max(dot(n, key), 0.0);
    let fill_diffuse = max(dot(n, fill), 0.0);
    let half_vector = normalize(key + to_eye);
    // Powers by multiplication, not pow (see `encode`): x^40 = x^32 x^8.
    let h2 = square(max(dot(n, half_vector), 0.0));
    let h8 = square(square(h2));
    let specular = square(square(h8)) * h8 * 0.18;
    // A soft rim separates the hands from the background.
    let edge = 1.0 - max(dot(n, to_eye), 0.0);
    let rim = edge * edge * edge * 0.12;
    let albedo = in.color.rgb;
    let lit = albedo * (0.35 * ambient + 0.85 * diffuse + 0.18 * fill_diffuse)
        + vec3<f32>(specular + rim);
    return vec4<f32>(encode(lit), in.color.a);
}

@fragment
fn fs_unlit(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(encode(in.color.rgb), in.color.a);
}

// Lines every 10 cm and every metre, anti-aliased by their screen-space width, fading out with
// distance from the scene's centre (stored in the vertex colour's rgb, the fade radius in a).
@fragment
fn fs_grid(in: VertexOut) -> @location(0) vec4<f32> {
    let p = in.world.xz;
    let fine = abs(fract(p * 10.0 - 0.5) - 0.5) / fwidth(p * 10.0);
    let coarse = abs(fract(p - 0.5) - 0.5) / fwidth(p);
    let fine_line = 1.0 - min(min(fine.x, fine.y), 1.0);
    let coarse_line = 1.0 - min(min(coarse.x, coarse.y), 1.0);
    let fade = 1.0 - smoothstep(0.0, in.color.a, length(p - in.color.xz));
    let alpha = max(fine_line * 0.35, coarse_line * 0.8) * fade;
    let tint = vec3<f32>(0.55, 0.57, 0.6);
    return vec4<f32>(encode(tint) * alpha, alpha);
}

// A full-screen triangle with a vertical gradient, drawn first. The gradient's ends are
// encoded per vertex and interpolated as they are, so a sky pixel costs no transfer function.
struct SkyOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec3<f32>,
};

@vertex
fn vs_sky(@builtin(vertex_index) index: u32) -> SkyOut {
    let x = f32((index << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(index & 2u) * 2.0 - 1.0;
    let bottom = encode(vec3<f32>(0.045, 0.05, 0.06));
    let top = encode(vec3<f32>(0.16, 0.19, 0.24));
    var out: SkyOut;
    out.clip = vec4<f32>(x, y, 1.0, 1.0);
    // The triangle reaches y = 3, past the screen's top edge: extrapolate linearly, which
    // interpolates back to exactly `top` at y = 1.
    out.color = mix(bottom, top, y * 0.5 + 0.5);
    return out;
}

@fragment
fn fs_sky(in: SkyOut) -> @location(0) vec4<f32> {
    return vec4<f32>(in.color, 1.0);
}
