// Each WGSL builtin the kernels use, evaluated on the device from a buffer (so
// nothing folds at shader creation), for `lightbench validate --wgsl-builtins`.
// One pipeline per builtin: BUILTIN selects it (the codes of study::builtins).

override BUILTIN: u32 = 0u;
// The per-item kernels' workgroup (VERTEX_WORKGROUP in types.wgsl, which this
// module does not include).
const BUILTIN_WORKGROUP: u32 = 256u;

@group(0) @binding(0) var<storage, read> builtin_in: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> builtin_out: array<vec4<f32>>;

fn builtin_of(a: vec4<f32>) -> vec4<f32> {
    switch BUILTIN {
        case 0u: { return vec4<f32>(pow(a.x, a.y)); }
        case 1u: { return vec4<f32>(exp2(a.x)); }
        case 2u: { return vec4<f32>(log2(a.x)); }
        case 3u: { return vec4<f32>(inverseSqrt(a.x)); }
        case 4u: { return vec4<f32>(sqrt(a.x)); }
        case 5u: { return vec4<f32>(acos(a.x)); }
        case 6u: { return vec4<f32>(cos(a.x)); }
        case 7u: { return vec4<f32>(normalize(a.xyz), 0.0); }
        case 8u: { return vec4<f32>(length(a.xyz)); }
        case 9u: { return vec4<f32>(smoothstep(a.x, a.y, a.z)); }
        case 10u: { return vec4<f32>(a.x / a.y); }
        case 11u: { return vec4<f32>(ldexp(a.x, i32(a.y))); }
        default: {
            let f = frexp(a.x);
            return vec4<f32>(f.fract, f32(f.exp), 0.0, 0.0);
        }
    }
}

@compute @workgroup_size(BUILTIN_WORKGROUP)
fn eval_builtin(@builtin(global_invocation_id) gid: vec3<u32>,
                @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * BUILTIN_WORKGROUP;
    if (i >= arrayLength(&builtin_out)) {
        return;
    }
    builtin_out[i] = builtin_of(builtin_in[i]);
}
