//! A kernel's module with its override values applied and its dead branches
//! removed, before the driver sees it.
//!
//! The specialized kernels choose their code by override constants
//! (`shaders/features.wgsl`): `if (NUMERICS == NUMERICS_FAST)`, `if (HAS_SPOT)`.
//! naga folds those conditions to constants when it applies the overrides but
//! keeps both sides of each branch in the SPIR-V it writes, and lavapipe inlines
//! every call before it drops them: each of a kernel's light calls carried every
//! variant's and every kind's code into the driver's optimizer, which spent
//! most of a kernel's build time removing it again. Here the taken side of each
//! such branch replaces the branch, the statements after a `return` go, and so
//! do the functions nothing calls any more. What is left runs exactly as before:
//! the same statements in the same order, so the same bits (the suite holds
//! every kernel to the uber kernel and to the reference).

use naga::valid::{Capabilities, ValidationFlags, Validator};
use naga::{Block, Expression, Function, Literal, Module, ShaderStage, Statement};

/// Why a module could not be specialized: the step that failed, in naga's words.
#[derive(Debug, thiserror::Error)]
pub enum PruneError {
    #[error("parsing: {0}")]
    Parse(String),
    #[error("validation: {0}")]
    Validation(String),
    #[error("applying the overrides: {0}")]
    Overrides(String),
    #[error("validation after pruning: {0}")]
    Pruned(String),
}

/// `source`'s module for the compute entry point `entry` with `constants`
/// applied to its overrides (every other override keeps its default) and the
/// branches they decide pruned, validated again. On an error the caller can
/// hand wgpu the WGSL itself, which reports the problem in its own terms.
pub fn specialize(
    source: &str,
    entry: &str,
    constants: &[(&str, f64)],
) -> Result<Module, PruneError> {
    let module = naga::front::wgsl::parse_str(source)
        .map_err(|e| PruneError::Parse(e.emit_to_string(source)))?;
    let info = validator()
        .validate(&module)
        .map_err(|e| PruneError::Validation(e.to_string()))?;
    let constants: naga::back::PipelineConstants =
        constants.iter().map(|&(k, v)| (k.to_string(), v)).collect();
    let (module, _) = naga::back::pipeline_constants::process_overrides(
        &module,
        &info,
        Some((ShaderStage::Compute, entry)),
        &constants,
    )
    .map_err(|e| PruneError::Overrides(e.to_string()))?;
    let mut module = module.into_owned();
    prune_module(&mut module);
    validator()
        .validate(&module)
        .map_err(|e| PruneError::Pruned(e.to_string()))?;
    Ok(module)
}

/// Every capability: wgpu validates the module again against the device's own.
fn validator() -> Validator {
    Validator::new(ValidationFlags::all(), Capabilities::all())
}

/// Prunes every function and entry point, then drops what is no longer used.
fn prune_module(module: &mut Module) {
    let mut functions = std::mem::take(&mut module.functions);
    for (_, f) in functions.iter_mut() {
        prune_function(module, f);
    }
    module.functions = functions;
    let mut entry_points = std::mem::take(&mut module.entry_points);
    for ep in &mut entry_points {
        prune_function(module, &mut ep.function);
    }
    module.entry_points = entry_points;
    naga::compact::compact(module, naga::compact::KeepUnused::No);
}

fn prune_function(module: &Module, f: &mut Function) {
    let body = std::mem::take(&mut f.body);
    f.body = prune_block(module, f, body);
    // `compact` keeps every named expression (a `let`) alive, a pruned branch's
    // too, and one naming a call's result would keep a handle to a function it
    // drops. The names only label the SPIR-V; the live ones are dropped with them.
    f.named_expressions.clear();
}

/// The statements of `block` with each constant `if` replaced by its taken
/// side, and nothing after a statement that leaves the block.
fn prune_block(module: &Module, f: &Function, block: Block) -> Block {
    let mut out = Block::new();
    for (statement, span) in block.span_into_iter() {
        match statement {
            Statement::If {
                condition,
                accept,
                reject,
            } => match const_bool(module, f, condition) {
                // The taken side's statements join this block: an `if` is not a
                // target of `break` or `continue`, so they mean what they did.
                Some(taken) => {
                    let side = prune_block(module, f, if taken { accept } else { reject });
                    out.extend_block(side);
                }
                None => out.push(
                    Statement::If {
                        condition,
                        accept: prune_block(module, f, accept),
                        reject: prune_block(module, f, reject),
                    },
                    span,
                ),
            },
            Statement::Block(inner) => {
                out.push(Statement::Block(prune_block(module, f, inner)), span)
            }
            Statement::Loop {
                body,
                continuing,
                break_if,
            } => out.push(
                Statement::Loop {
                    body: prune_block(module, f, body),
                    continuing: prune_block(module, f, continuing),
                    break_if,
                },
                span,
            ),
            Statement::Switch {
                selector,
                mut cases,
            } => {
                for case in &mut cases {
                    case.body = prune_block(module, f, std::mem::take(&mut case.body));
                }
                out.push(Statement::Switch { selector, cases }, span);
            }
            other => out.push(other, span),
        }
        if out.last().is_some_and(leaves_block) {
            break;
        }
    }
    out
}

/// Whether control never passes from `s` to the next statement.
fn leaves_block(s: &Statement) -> bool {
    matches!(
        s,
        Statement::Return { .. } | Statement::Kill | Statement::Break | Statement::Continue
    )
}

/// The value of a condition that applying the overrides made constant.
fn const_bool(module: &Module, f: &Function, e: naga::Handle<Expression>) -> Option<bool> {
    let literal = match f.expressions[e] {
        Expression::Constant(c) => &module.global_expressions[module.constants[c].init],
        ref other => other,
    };
    match *literal {
        Expression::Literal(Literal::Bool(b)) => Some(b),
        _ => None,
    }
}
