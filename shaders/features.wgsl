// Specialization: `override` values set per scene at pipeline creation
// (src/kernel/features.rs); naga substitutes them before code generation, so a branch on
// a false gate is dead code. The defaults are the uber kernel: one loop over all
// lights with a runtime branch on kind, every model read from SceneParams.
// Each gate is one override (or a comparison of one): naga lowers `&&` and `||`
// to branches on a variable, which would not fold.

override SPECIALIZED: bool = false;
override HAS_DIRECTIONAL: bool = true;
override HAS_POINT: bool = true;
override HAS_SPOT: bool = true;
// The one edge profile every spot uses (CONE_*), or CONE_RUNTIME: each light's kind.y.
override SPOT_PROFILE: u32 = 4u; // CONE_RUNTIME
override SPOT_EXPONENT: bool = true;
// The one attenuation model every positioned light uses (ATTENUATION_*),
// ATTENUATION_SKIP where all are 1, or ATTENUATION_RUNTIME: each light's kind.z.
override ATTENUATION_MODEL: u32 = 3u; // ATTENUATION_RUNTIME
// Specialized only: the polynomial's orders (LightData.kind.w) where every
// polynomial light has the same, else ORDERS_RUNTIME: each light's kind.w.
override ATTENUATION_ORDERS: u32 = 16u; // ORDERS_RUNTIME
override SPECULAR: bool = true;
// emissive + ambient is non-zero
override BASE: bool = true;
// The scene has a model matrix: per-vertex kernels transform positions and normals.
override HAS_MODEL_MATRIX: bool = true;
override SPECULAR_MODEL: u32 = 2u; // SPECULAR_RUNTIME
// Specialized only: the material's shininess where it is a whole number in
// 1..=MAX_WHOLE_POWER (raised by whole_power), else 0.
override SPECULAR_POWER: u32 = 0u;
override GAMMA_MODE: u32 = 4u; // GAMMA_RUNTIME
// The lights are in the uniform array (at most UNIFORM_LIGHT_CAPACITY): set for
// uber and specialized kernels alike.
override UNIFORM_LIGHTS: bool = false;
// Specialized only: how many lights of each kind, so the loop bounds are known
// when the pipeline is compiled.
override N_DIRECTIONAL: u32 = 0u;
override N_POINT: u32 = 0u;
override N_SPOT: u32 = 0u;
// How the formulas are evaluated (NUMERICS_*): the stable forms (precise, the
// default), the lecture's literal ones, cheaper approximations, or precise with a
// compensated sum over lights. Set for uber and specialized kernels alike.
override NUMERICS: u32 = 0u; // NUMERICS_PRECISE
// The precise variant's range checks (safe_normalize, incidence) as selects
// rather than branches: set by the device tuning (gpu/tuning.rs) where selects measured
// faster, llvmpipe before Mesa 25; Mesa 25 skips a branch side no lane takes
// (docs/measurements.md). The values are the same bit for bit either way.
override BRANCH_FREE_RANGES: bool = false;
// The per-texel kernel shades every texel, background included, and keeps a
// surface's color by a select, so no uniform load sits inside a branch: set by the
// device tuning (gpu/tuning.rs) with BRANCH_FREE_RANGES, for llvmpipe before Mesa 25,
// which runs both sides of a divergent branch anyway and reads a uniform inside
// one lane by lane (docs/measurements.md). Same bits either way (tested).
override BRANCH_FREE_TEXELS: bool = false;
