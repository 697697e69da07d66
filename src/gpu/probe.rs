//! Probes of the device behaviours that change results, run once per device:
//! denormals, contraction into fma, pow(0, 0), acos just outside its domain, and
//! whether the compensated sum over lights survives the driver's compiler.

use serde::Serialize;

use super::Gpu;
use crate::error::Result;
use crate::kernel::layout::NUMERICS_COMPENSATED;
use crate::kernel::wgsl;

/// What one backend does where the WGSL rules allow a choice.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Behaviour {
    /// A subnormal input survives a multiplication by 1 (else it is flushed to 0).
    pub subnormal_inputs_kept: bool,
    /// A product of normal numbers with a subnormal result is kept.
    pub subnormal_results_kept: bool,
    /// a·a − fl(a·a) is non-zero: the multiply and subtract were fused into an fma.
    pub fma_contraction: bool,
    /// pow(0, 0) as computed (1 on a CPU, 0 on llvmpipe; the kernels never rely on it).
    pub pow_0_0: f32,
    /// acos of the f32 after 1 (NaN, or a clamped value; the kernels clamp first).
    pub acos_above_1: f32,
    /// The naive sum of 1 and 1024 terms of 2^-25 (exactly 1 in f32 round-to-nearest).
    pub naive_sum: f32,
    /// The same sum through the kernels' compensated `sum_add`: 1 + 2^-15 exactly
    /// when the compensation survives compilation.
    pub compensated_sum: f32,
    /// Textbook Kahan with every operand visible to the compiler: whether the
    /// compiler cancels (t - s) - y, which is why `sum_add` hides a factor of 1.
    pub plain_kahan_sum: f32,
    /// Loop iterations one invocation may run in total, where the driver limits
    /// them (llvmpipe: 65535, after which every loop exits after one iteration).
    pub loop_budget: Option<u32>,
}

impl Behaviour {
    /// Whether the compensated variant's correction survived the compiler.
    pub fn compensated_sum_survives(&self) -> bool {
        self.compensated_sum == PROBE_EXACT_SUM
    }

    /// One line per behaviour, for reports.
    pub fn describe(&self) -> Vec<(String, String)> {
        let yes = |b: bool, t: &str, f: &str| if b { t } else { f }.to_string();
        vec![
            (
                "subnormal inputs".into(),
                yes(self.subnormal_inputs_kept, "kept", "flushed to 0"),
            ),
            (
                "subnormal results".into(),
                yes(self.subnormal_results_kept, "kept", "flushed to 0"),
            ),
            (
                "a*b - c".into(),
                yes(self.fma_contraction, "fused (fma)", "rounded, not fused"),
            ),
            ("pow(0, 0)".into(), format!("{}", self.pow_0_0)),
            ("acos(1 + 2^-23)".into(), format!("{}", self.acos_above_1)),
            (
                "compensated sum".into(),
                format!(
                    "{} (naive {}, exact {})",
                    if self.compensated_sum_survives() {
                        "survives"
                    } else {
                        "optimized away"
                    },
                    self.naive_sum,
                    PROBE_EXACT_SUM
                ),
            ),
            (
                "loop iterations".into(),
                match self.loop_budget {
                    Some(b) => format!(
                        "at most {b} per invocation in total: scenes with more lights are refused"
                    ),
                    None => format!("no limit seen up to {LOOP_BUDGET_TRIES}"),
                },
            ),
            (
                "textbook Kahan sum".into(),
                if self.plain_kahan_sum == PROBE_EXACT_SUM {
                    "survives".into()
                } else {
                    format!("optimized away ({})", self.plain_kahan_sum)
                },
            ),
        ]
    }
}

/// 1 + 1024 · 2^-25.
pub const PROBE_EXACT_SUM: f32 = 1.0 + 1.0 / 32768.0;
const PROBE_TERMS: usize = 1025;

/// The probe's inputs (see shaders/probe.wgsl).
pub fn probe_inputs() -> Vec<f32> {
    let a = 1.0f32 + 1.0 / 4096.0;
    let mut v = vec![
        1e-40,
        1.0,
        1e-20,
        a,
        a * a,
        0.0,
        f32::from_bits(1.0f32.to_bits() + 1),
        PROBE_TERMS as f32,
    ];
    v.push(1.0);
    v.extend(std::iter::repeat_n(1.0 / 33_554_432.0, PROBE_TERMS - 1));
    v
}

/// Loop iterations the budget probe tries: more than any scene needs per point.
pub const LOOP_BUDGET_TRIES: u32 = 1 << 22;

impl Gpu {
    /// Runs the probe shader (a few milliseconds plus two pipeline builds).
    pub fn probe(&self) -> Result<Behaviour> {
        let out = self.run_probe(wgsl::PROBE_ENTRY, &probe_inputs())?;
        Ok(Behaviour {
            subnormal_inputs_kept: out[0] != 0.0,
            subnormal_results_kept: out[1] != 0.0,
            fma_contraction: out[2] != 0.0,
            pow_0_0: out[3],
            acos_above_1: out[4],
            naive_sum: out[5],
            compensated_sum: out[6],
            plain_kahan_sum: out[7],
            loop_budget: self.loop_budget()?,
        })
    }

    /// The loop iterations one invocation may run in total (`None`: no limit up to
    /// [`LOOP_BUDGET_TRIES`]); probed once, then cached.
    pub fn loop_budget(&self) -> Result<Option<u32>> {
        if let Some(b) = self.injected_loop_budget() {
            return Ok(Some(b));
        }
        if let Some(b) = self.loop_budget.get() {
            return Ok(*b);
        }
        let tries = LOOP_BUDGET_TRIES;
        let ran = self.run_probe("probe_loop_budget", &[tries as f32])?[0] as u32;
        let budget = (ran < tries).then_some(ran);
        Ok(*self.loop_budget.get_or_init(|| budget))
    }

    /// Runs one entry point of probe.wgsl on `inputs`; returns its 8 outputs.
    fn run_probe(&self, entry: &str, inputs: &[f32]) -> Result<[f32; 8]> {
        let constants = [("NUMERICS", f64::from(NUMERICS_COMPENSATED))];
        let program = super::InOut {
            what: "the device probe",
            source: wgsl::PROBE,
            entry,
            constants: &constants,
        };
        let bytes = self.run_in_out(&program, bytemuck::cast_slice(inputs), 8 * 4, (1, 1))?;
        let mut out = [0f32; 8];
        out.copy_from_slice(bytemuck::cast_slice(&bytes));
        Ok(out)
    }
}
