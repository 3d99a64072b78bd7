//! FMI 3.0's two derivative functions against each other and against the
//! model: at 200 random operating points of each interface (Model Exchange in
//! continuous-time mode, its states and inputs set; Co-Simulation in step
//! mode after a few steps, its inputs set), with random seeds `u` (over the
//! knowns) and `v` (over the unknowns),
//!
//! - `vᵀ (J u) = (Jᵀ v)ᵀ u` to rounding, with `J u` from
//!   `fmi3GetDirectionalDerivative` and `Jᵀ v` from `fmi3GetAdjointDerivative`
//!   (the FMI 3.0 standard: the adjoint derivative is `vᵀ J` for the seed `v`
//!   over the unknowns, the directional derivative `J u` for the seed `u`
//!   over the knowns);
//! - both against `J` from central differences of `fmi3GetFloat64` of the
//!   unknowns, each known moved by `fmi3SetContinuousStates` (a state) or
//!   `fmi3SetFloat64` (an input) and set back.
//!
//! The knowns are those docs/fmu.md names: in Model Exchange the continuous
//! states and the Real inputs, with the state derivatives and the Real
//! outputs as unknowns; in Co-Simulation the Real inputs, with the Real
//! outputs as unknowns. The worst relative errors are printed
//! (`cargo test --test abi fmi3_derivatives -- --nocapture`).

use fmu_test_kit::fmi3::{fmi3_type, fmi3OK};
use fmu_test_kit::{Instance3, ModelDescription, Variable, packaged3};

/// Operating points per interface.
const POINTS: usize = 200;
/// `vᵀ(Ju)` and `(Jᵀv)ᵀu` agree to this, relative to the sum of the
/// magnitudes of their terms: both are the same products, summed in another
/// order, and a few rounding errors of each apart.
const ROUNDING: f64 = 1e-12;
/// The automatic derivatives agree with the extrapolated central
/// differences to this, relative to the magnitude of the row's terms: with a
/// relative step of 1e-3 the truncation error is of order 1e-12 of the fifth
/// derivative, the rounding error of order 1e-13 of the value.
const DIFFERENCE: f64 = 1e-6;
/// The step of a central difference, relative to the known's scale.
const RELATIVE_STEP: f64 = 1e-3;

/// A small deterministic generator (SplitMix64): the same points every run.
struct Random(u64);

impl Random {
    /// A number in `[lo, hi)`.
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * (z >> 11) as f64 / (1u64 << 53) as f64
    }

    fn seed(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.uniform(-1.0, 1.0)).collect()
    }
}

/// A random state of the car, moving above the blend speed (docs/model.md:
/// where the model follows the note's smooth equations): x, y, v, beta, psi, w_z.
fn random_state(random: &mut Random) -> [(&'static str, f64); 6] {
    [
        ("x", random.uniform(-500.0, 500.0)),
        ("y", random.uniform(-500.0, 500.0)),
        ("v", random.uniform(3.0, 45.0)),
        ("beta", random.uniform(-0.15, 0.15)),
        ("psi", random.uniform(-7.0, 7.0)),
        ("w_z", random.uniform(-0.6, 0.6)),
    ]
}

/// Random Real inputs within their declared ranges, a hundredth of the range
/// away from either end so that the differences stay inside (the wind to a
/// quarter of its range, a storm already).
fn random_inputs(model: &ModelDescription, random: &mut Random) -> Vec<(String, f64)> {
    real_inputs(model)
        .map(|input| {
            let (lo, hi) = (input.min.unwrap_or(-1.0), input.max.unwrap_or(1.0));
            let (lo, hi) = if input.name == "v_wind" {
                (lo / 4.0, hi / 4.0)
            } else {
                (lo, hi)
            };
            let margin = (hi - lo) / 100.0;
            (input.name.clone(), random.uniform(lo + margin, hi - margin))
        })
        .collect()
}

fn real_inputs(model: &ModelDescription) -> impl Iterator<Item = &Variable> {
    model
        .with_causality("input")
        .filter(|v| fmi3_type(v) == "Float64")
}

fn real_outputs(model: &ModelDescription) -> impl Iterator<Item = &Variable> {
    model
        .with_causality("output")
        .filter(|v| fmi3_type(v) == "Float64")
}

/// A known of the Jacobian and how the difference quotients move it.
#[derive(Clone, Copy)]
enum Known {
    /// The continuous state at this index of the state vector.
    State(usize),
    /// The Real input with this value reference.
    Input(u32),
}

/// The worst relative errors of one interface.
#[derive(Default, Debug)]
struct Worst {
    adjoint_identity: f64,
    directional_vs_differences: f64,
    adjoint_vs_differences: f64,
}

impl Worst {
    fn check(&self, interface: &str) {
        println!(
            "fmi3 {interface}, {POINTS} points: worst |vᵀ(Ju) − (Jᵀv)ᵀu| relative {:.2e}; \
             worst J u vs central differences {:.2e}; worst Jᵀ v vs central differences {:.2e}",
            self.adjoint_identity, self.directional_vs_differences, self.adjoint_vs_differences
        );
        assert!(
            self.adjoint_identity <= ROUNDING,
            "{interface}: vᵀ(Ju) and (Jᵀv)ᵀu differ by {:e} relative, more than rounding ({ROUNDING:e})",
            self.adjoint_identity
        );
        assert!(
            self.directional_vs_differences <= DIFFERENCE,
            "{interface}: the directional derivative differs from central differences by {:e} relative (at most {DIFFERENCE:e})",
            self.directional_vs_differences
        );
        assert!(
            self.adjoint_vs_differences <= DIFFERENCE,
            "{interface}: the adjoint derivative differs from central differences by {:e} relative (at most {DIFFERENCE:e})",
            self.adjoint_vs_differences
        );
    }
}

/// One operating point: the instance, its unknowns and knowns.
struct Point<'a> {
    fmu: &'a Instance3,
    unknowns: Vec<u32>,
    known_vrs: Vec<u32>,
    knowns: Vec<Known>,
    /// The known values at the point, and their scales (magnitude or nominal).
    values: Vec<f64>,
    scales: Vec<f64>,
}

impl Point<'_> {
    /// Sets the known `j` to `value`.
    fn set(&self, j: usize, value: f64, states: &mut [f64]) {
        let status = match self.knowns[j] {
            Known::State(i) => {
                states[i] = value;
                self.fmu.set_continuous_states(states)
            }
            Known::Input(vr) => self.fmu.set_float64(&[vr], &[value]),
        };
        assert_eq!(status, fmi3OK, "setting known {j} to {value}");
    }

    fn unknowns_now(&self) -> Vec<f64> {
        let (status, values) = self.fmu.get_float64(&self.unknowns);
        assert_eq!(status, fmi3OK, "fmi3GetFloat64 of the unknowns");
        values
    }

    /// The central difference of the unknowns along the known `j` with the
    /// step `h`, the known set back afterwards.
    fn central(&self, j: usize, h: f64, states: &mut [f64]) -> Vec<f64> {
        self.set(j, self.values[j] + h, states);
        let plus = self.unknowns_now();
        self.set(j, self.values[j] - h, states);
        let minus = self.unknowns_now();
        self.set(j, self.values[j], states);
        plus.iter()
            .zip(&minus)
            .map(|(p, m)| (p - m) / (2.0 * h))
            .collect()
    }

    /// The Jacobian by central differences, column by column, each
    /// extrapolated from the steps `h` and `h/2` (Richardson: the error of
    /// `(4 D(h/2) − D(h))/3` is of order `h⁴`, which lets `h` be large enough
    /// that rounding stays small where the tyre curves bend sharply).
    fn differences(&self) -> Vec<Vec<f64>> {
        let nx = self.fmu.fmu.model.derivatives.len();
        let (status, mut states) = if self.knowns.iter().any(|k| matches!(k, Known::State(_))) {
            self.fmu.get_continuous_states(nx)
        } else {
            (fmi3OK, Vec::new())
        };
        assert_eq!(status, fmi3OK);
        (0..self.knowns.len())
            .map(|j| {
                let h = RELATIVE_STEP * self.scales[j];
                let coarse = self.central(j, h, &mut states);
                let fine = self.central(j, h / 2.0, &mut states);
                fine.iter()
                    .zip(&coarse)
                    .map(|(f, c)| (4.0 * f - c) / 3.0)
                    .collect()
            })
            .collect()
    }

    /// Checks this point with random seeds, into `worst`.
    fn check(&self, random: &mut Random, worst: &mut Worst) {
        let u = random.seed(self.knowns.len());
        let v = random.seed(self.unknowns.len());
        let (status, ju) = self
            .fmu
            .directional_derivative(&self.unknowns, &self.known_vrs, &u);
        assert_eq!(
            status,
            fmi3OK,
            "fmi3GetDirectionalDerivative: {:?}",
            self.fmu.log.messages()
        );
        let (status, jtv) = self
            .fmu
            .adjoint_derivative(&self.unknowns, &self.known_vrs, &v);
        assert_eq!(
            status,
            fmi3OK,
            "fmi3GetAdjointDerivative: {:?}",
            self.fmu.log.messages()
        );
        let forward: f64 = v.iter().zip(&ju).map(|(a, b)| a * b).sum();
        let reverse: f64 = jtv.iter().zip(&u).map(|(a, b)| a * b).sum();
        let columns = self.differences();
        // The magnitude of the terms of vᵀ J u.
        let magnitude: f64 = (0..self.unknowns.len())
            .map(|i| {
                (0..self.knowns.len())
                    .map(|j| (v[i] * columns[j][i] * u[j]).abs())
                    .sum::<f64>()
            })
            .sum();
        let identity = (forward - reverse).abs() / magnitude.max(f64::MIN_POSITIVE);
        worst.adjoint_identity = worst.adjoint_identity.max(identity);
        for (i, ju_i) in ju.iter().enumerate() {
            let row: f64 = (0..self.knowns.len()).map(|j| columns[j][i] * u[j]).sum();
            let scale: f64 = (0..self.knowns.len())
                .map(|j| (columns[j][i] * u[j]).abs())
                .sum();
            let error = relative(*ju_i, row, scale);
            worst.directional_vs_differences = worst.directional_vs_differences.max(error);
        }
        for (j, jtv_j) in jtv.iter().enumerate() {
            let column: f64 = (0..self.unknowns.len()).map(|i| v[i] * columns[j][i]).sum();
            let scale: f64 = (0..self.unknowns.len())
                .map(|i| (v[i] * columns[j][i]).abs())
                .sum();
            let error = relative(*jtv_j, column, scale);
            worst.adjoint_vs_differences = worst.adjoint_vs_differences.max(error);
        }
    }
}

/// `|a − b|` relative to `scale`, where a scale below 1e-9 (a row or column
/// of zeros, up to the differences' rounding) counts as 1e-9.
fn relative(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(1e-9)
}

/// The scale of a known: its magnitude, at least its nominal (or 1).
fn scale(variable: &Variable, value: f64) -> f64 {
    value.abs().max(variable.nominal.unwrap_or(1.0))
}

#[test]
fn model_exchange_directional_and_adjoint_derivatives_agree_with_each_other_and_with_differences() {
    let model = &packaged3().model;
    let mut random = Random(0x5EED_0001);
    let mut worst = Worst::default();
    let states = model.continuous_states();
    let derivatives = model.state_derivatives();
    for point in 0..POINTS {
        let gear = 1 + point % 5;
        let tyre_model = 1 + point % 2;
        let fmu = Instance3::model_exchange(&format!("adjoint ME {point}")).initialize(
            None,
            &[("gear", gear as f64), ("tyreModel", tyre_model as f64)],
        );
        loop {
            let (status, update) = fmu.update_discrete_states();
            assert_eq!(status, fmi3OK);
            if !update.discrete_states_need_update {
                break;
            }
        }
        assert_eq!(fmu.enter_continuous_time_mode(), fmi3OK);
        let state = random_state(&mut random);
        let x: Vec<f64> = states
            .iter()
            .map(|s| {
                state
                    .iter()
                    .find(|(n, _)| *n == s.name)
                    .expect("a state of the car")
                    .1
            })
            .collect();
        assert_eq!(fmu.set_continuous_states(&x), fmi3OK);
        let inputs = random_inputs(model, &mut random);
        for (name, value) in &inputs {
            assert_eq!(fmu.set_by_name(name, *value), fmi3OK, "{name} = {value}");
        }
        let mut unknowns: Vec<u32> = derivatives.iter().map(|d| d.value_reference).collect();
        unknowns.extend(real_outputs(model).map(|o| o.value_reference));
        let mut knowns: Vec<Known> = (0..states.len()).map(Known::State).collect();
        let mut known_vrs: Vec<u32> = states.iter().map(|s| s.value_reference).collect();
        let mut values = x.clone();
        let mut scales: Vec<f64> = states.iter().zip(&x).map(|(s, &v)| scale(s, v)).collect();
        for (name, value) in &inputs {
            let input = model.variable(name);
            knowns.push(Known::Input(input.value_reference));
            known_vrs.push(input.value_reference);
            values.push(*value);
            scales.push(scale(input, *value));
        }
        let point = Point {
            fmu: &fmu,
            unknowns,
            known_vrs,
            knowns,
            values,
            scales,
        };
        point.check(&mut random, &mut worst);
    }
    worst.check("Model Exchange");
}

#[test]
fn co_simulation_directional_and_adjoint_derivatives_agree_with_each_other_and_with_differences() {
    let model = &packaged3().model;
    let mut random = Random(0x5EED_0002);
    let mut worst = Worst::default();
    for point in 0..POINTS {
        let state = random_state(&mut random);
        let mut start: Vec<(&str, f64)> = state.to_vec();
        start.push(("gear", (1 + point % 5) as f64));
        start.push(("tyreModel", (1 + point % 2) as f64));
        let fmu = Instance3::initialized_co_simulation(&format!("adjoint CS {point}"), &start);
        // A few steps under random inputs, to a point of the trajectory.
        let mut t = 0.0;
        for _ in 0..(point % 4) {
            for (name, value) in random_inputs(model, &mut random) {
                assert_eq!(fmu.set_by_name(&name, value), fmi3OK);
            }
            let (status, _) = fmu.do_step(t, 0.01);
            assert_eq!(
                status,
                fmi3OK,
                "fmi3DoStep at {t}: {:?}",
                fmu.log.messages()
            );
            t += 0.01;
        }
        let inputs = random_inputs(model, &mut random);
        for (name, value) in &inputs {
            assert_eq!(fmu.set_by_name(name, *value), fmi3OK, "{name} = {value}");
        }
        let unknowns: Vec<u32> = real_outputs(model).map(|o| o.value_reference).collect();
        let (mut knowns, mut known_vrs, mut values, mut scales) = (vec![], vec![], vec![], vec![]);
        for (name, value) in &inputs {
            let input = model.variable(name);
            knowns.push(Known::Input(input.value_reference));
            known_vrs.push(input.value_reference);
            values.push(*value);
            scales.push(scale(input, *value));
        }
        let point = Point {
            fmu: &fmu,
            unknowns,
            known_vrs,
            knowns,
            values,
            scales,
        };
        point.check(&mut random, &mut worst);
    }
    worst.check("Co-Simulation");
}
