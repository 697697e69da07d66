//! WGSL checks that need no GPU: every shipped source parses and validates with
//! naga, and the Rust mirrors of the WGSL structs and constants agree with it.

use std::mem::{offset_of, size_of};

use lightbench::gpu_types::{self, LightData, SceneParams};
use lightbench::shaders;
use naga::valid::{Capabilities, ValidationFlags, Validator};

fn parse(name: &str, source: &str) -> naga::Module {
    naga::front::wgsl::parse_str(source)
        .unwrap_or_else(|e| panic!("{name}: WGSL parse error:\n{}", e.emit_to_string(source)))
}

fn validate(name: &str, source: &str) -> naga::Module {
    let module = parse(name, source);
    Validator::new(ValidationFlags::all(), Capabilities::empty())
        .validate(&module)
        .unwrap_or_else(|e| {
            panic!(
                "{name}: WGSL validation error:\n{}",
                e.emit_to_string(source)
            )
        });
    module
}

#[test]
fn every_shipped_shader_validates() {
    assert!(!shaders::ALL.is_empty());
    for (name, source) in shaders::ALL {
        let module = validate(name, source);
        assert!(!module.entry_points.is_empty(), "{name} has no entry point");
    }
    // The function library on its own (no bindings), as later kernels include it.
    validate(
        "types+lighting",
        &[shaders::TYPES, shaders::LIGHTING].concat(),
    );
}

#[test]
fn validation_rejects_a_broken_shader() {
    // The check above must be able to fail: a type error is caught.
    let broken = shaders::VERTEX.replace("return 1.0 / (k.x", "return 1u / (k.x");
    assert_ne!(
        broken,
        shaders::VERTEX,
        "the replaced text is gone from the shader"
    );
    let module = naga::front::wgsl::parse_str(&broken);
    let invalid = match module {
        Err(_) => true,
        Ok(m) => Validator::new(ValidationFlags::all(), Capabilities::empty())
            .validate(&m)
            .is_err(),
    };
    assert!(invalid);
}

#[test]
fn vertex_entry_point_and_workgroup_size_match_rust() {
    let module = validate("vertex", shaders::VERTEX);
    let entry = module
        .entry_points
        .iter()
        .find(|e| e.name == shaders::VERTEX_ENTRY)
        .expect("entry point named in shaders::VERTEX_ENTRY");
    assert_eq!(entry.stage, naga::ShaderStage::Compute);
    assert_eq!(entry.workgroup_size, [shaders::VERTEX_WORKGROUP, 1, 1]);
    assert_eq!(
        u32_constant(&module, "VERTEX_WORKGROUP"),
        shaders::VERTEX_WORKGROUP
    );
}

/// (member name, offset) pairs and the size of a WGSL struct, from naga's layouter.
fn wgsl_layout(module: &naga::Module, name: &str) -> (Vec<(String, u32)>, u32) {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).expect("layout");
    let (handle, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("struct {name} not in the shader"));
    let naga::TypeInner::Struct { members, .. } = &ty.inner else {
        panic!("{name} is not a struct");
    };
    let fields = members
        .iter()
        .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
        .collect();
    (fields, layouter[handle].size)
}

macro_rules! rust_layout {
    ($t:ty { $($field:ident),* $(,)? }) => {
        (
            vec![$((stringify!($field).to_string(), offset_of!($t, $field) as u32)),*],
            size_of::<$t>() as u32,
        )
    };
}

#[test]
fn struct_layouts_match_naga() {
    let module = validate("vertex", shaders::VERTEX);
    assert_eq!(
        wgsl_layout(&module, "LightData"),
        rust_layout!(LightData {
            position,
            direction,
            radiance,
            attenuation,
            cone,
            kind
        })
    );
    assert_eq!(
        wgsl_layout(&module, "SceneParams"),
        rust_layout!(SceneParams {
            camera,
            base,
            diffuse,
            specular,
            gamma,
            modes
        })
    );
}

fn u32_constant(module: &naga::Module, name: &str) -> u32 {
    let (_, c) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("constant {name} not in the shader"));
    match module.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => v,
        ref other => panic!("{name} is not a u32 literal: {other:?}"),
    }
}

#[test]
fn shared_constants_match_naga() {
    let module = validate("vertex", shaders::VERTEX);
    for (name, value) in [
        ("LIGHT_DIRECTIONAL", gpu_types::LIGHT_DIRECTIONAL),
        ("LIGHT_POINT", gpu_types::LIGHT_POINT),
        ("LIGHT_SPOT", gpu_types::LIGHT_SPOT),
        ("CONE_HARD", gpu_types::CONE_HARD),
        ("CONE_SMOOTH", gpu_types::CONE_SMOOTH),
        ("SPECULAR_PHONG", gpu_types::SPECULAR_PHONG),
        ("SPECULAR_BLINN", gpu_types::SPECULAR_BLINN),
        ("GAMMA_POWER", gpu_types::GAMMA_POWER),
        ("GAMMA_NONE", gpu_types::GAMMA_NONE),
        ("GAMMA_SRGB", gpu_types::GAMMA_SRGB),
    ] {
        assert_eq!(u32_constant(&module, name), value, "{name}");
    }
}
