//! An independent transcription of `docs/model.md` (parameter table, forces,
//! equations of motion I) and a fixed-step RK4 integrator, so that tests can
//! compute what the FMU should return without sharing any of its code.
//!
//! Valid where docs/model.md says Gerdts's equations hold: `v >= v_blend` and
//! `v*i_g*i_t/R >= w_idle`. The low-speed extension is not modelled here.

#![allow(non_snake_case)] // names as in docs/model.md: F_B, I_zz, e_SP, ...

/// The parameter table of docs/model.md, with this project's `w_idle` and `v_blend`.
#[derive(Debug, Clone, Copy)]
pub struct Params {
    pub m: f64,
    pub g: f64,
    pub l_f: f64,
    pub l_r: f64,
    pub e_SP: f64,
    pub R: f64,
    pub I_zz: f64,
    pub i_L: f64,
    pub c_w: f64,
    pub rho: f64,
    pub A: f64,
    pub c_y: f64,
    pub i_g: [f64; 5],
    pub i_t: f64,
    pub B_f: f64,
    pub C_f: f64,
    pub D_f: f64,
    pub E_f: f64,
    pub B_r: f64,
    pub C_r: f64,
    pub D_r: f64,
    pub E_r: f64,
    pub cAT1_f: f64,
    pub cAT2_f: f64,
    pub cAT1_r: f64,
    pub cAT2_r: f64,
    pub f_R0: f64,
    pub f_R1: f64,
    pub f_R4: f64,
    pub w_idle: f64,
    pub v_blend: f64,
}

pub const MODEL_TABLE: Params = Params {
    m: 1239.0,
    g: 9.81,
    l_f: 1.19016,
    l_r: 1.37484,
    e_SP: 0.5,
    R: 0.302,
    I_zz: 1752.0,
    i_L: 21.1,
    c_w: 0.3,
    rho: 1.249512,
    A: 1.4378946874,
    c_y: 0.3,
    i_g: [3.91, 2.002, 1.33, 1.0, 0.805],
    i_t: 3.91,
    B_f: 10.96,
    C_f: 1.3,
    D_f: 4560.4,
    E_f: -0.5,
    B_r: 12.67,
    C_r: 1.3,
    D_r: 3947.81,
    E_r: -0.5,
    cAT1_f: 2165.886,
    cAT2_f: 30.0,
    cAT1_r: 2167.479,
    cAT2_r: 30.0,
    f_R0: 0.009,
    f_R1: 0.002,
    f_R4: 0.0003,
    w_idle: 83.7758,
    v_blend: 1.0,
};

impl Params {
    /// Every parameter with the name the FMU gives it.
    pub fn named(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("m", self.m),
            ("g", self.g),
            ("l_f", self.l_f),
            ("l_r", self.l_r),
            ("e_SP", self.e_SP),
            ("R", self.R),
            ("I_zz", self.I_zz),
            ("i_L", self.i_L),
            ("c_w", self.c_w),
            ("rho", self.rho),
            ("A", self.A),
            ("c_y", self.c_y),
            ("i_g1", self.i_g[0]),
            ("i_g2", self.i_g[1]),
            ("i_g3", self.i_g[2]),
            ("i_g4", self.i_g[3]),
            ("i_g5", self.i_g[4]),
            ("i_t", self.i_t),
            ("B_f", self.B_f),
            ("C_f", self.C_f),
            ("D_f", self.D_f),
            ("E_f", self.E_f),
            ("B_r", self.B_r),
            ("C_r", self.C_r),
            ("D_r", self.D_r),
            ("E_r", self.E_r),
            ("cAT1_f", self.cAT1_f),
            ("cAT2_f", self.cAT2_f),
            ("cAT1_r", self.cAT1_r),
            ("cAT2_r", self.cAT2_r),
            ("f_R0", self.f_R0),
            ("f_R1", self.f_R1),
            ("f_R4", self.f_R4),
            ("w_idle", self.w_idle),
            ("v_blend", self.v_blend),
        ]
    }

    /// These parameters with each value replaced by `f(name, value)`, in
    /// the order of [`Params::named`].
    pub fn map(&self, mut f: impl FnMut(&str, f64) -> f64) -> Params {
        let values: Vec<f64> = self.named().into_iter().map(|(n, v)| f(n, v)).collect();
        let [
            m,
            g,
            l_f,
            l_r,
            e_SP,
            R,
            I_zz,
            i_L,
            c_w,
            rho,
            A,
            c_y,
            i_g1,
            i_g2,
            i_g3,
            i_g4,
            i_g5,
            i_t,
            B_f,
            C_f,
            D_f,
            E_f,
            B_r,
            C_r,
            D_r,
            E_r,
            cAT1_f,
            cAT2_f,
            cAT1_r,
            cAT2_r,
            f_R0,
            f_R1,
            f_R4,
            w_idle,
            v_blend,
        ] = values[..]
        else {
            panic!("Params::named lists {} parameters, not 35", values.len())
        };
        Params {
            m,
            g,
            l_f,
            l_r,
            e_SP,
            R,
            I_zz,
            i_L,
            c_w,
            rho,
            A,
            c_y,
            i_g: [i_g1, i_g2, i_g3, i_g4, i_g5],
            i_t,
            B_f,
            C_f,
            D_f,
            E_f,
            B_r,
            C_r,
            D_r,
            E_r,
            cAT1_f,
            cAT2_f,
            cAT1_r,
            cAT2_r,
            f_R0,
            f_R1,
            f_R4,
            w_idle,
            v_blend,
        }
    }

    /// The ratio of gear `gear` (1..=5).
    pub fn i_g(&self, gear: i32) -> f64 {
        self.i_g[usize::try_from(gear - 1).expect("gear >= 1")]
    }
}

/// The lateral tyre force law, with the FMU's codes of `tyreModel`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TyreModel {
    AT = 1,
    Pacejka = 2,
}

#[derive(Debug, Clone, Copy)]
pub struct Inputs {
    pub delta: f64,
    pub F_B: f64,
    pub phi: f64,
    pub gear: i32,
    pub v_wind: f64,
}

impl Inputs {
    /// The inputs' start values: coasting in third gear.
    pub const START: Inputs = Inputs {
        delta: 0.0,
        F_B: 0.0,
        phi: 0.0,
        gear: 3,
        v_wind: 0.0,
    };
}

/// The state of equations of motion I, in the order of `common::STATES`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    pub x: f64,
    pub y: f64,
    pub v: f64,
    pub beta: f64,
    pub psi: f64,
    pub w_z: f64,
}

impl State {
    /// The states' start values.
    pub const START: State = State {
        x: 0.0,
        y: 0.0,
        v: 20.0,
        beta: 0.0,
        psi: 0.0,
        w_z: 0.0,
    };

    pub fn to_array(self) -> [f64; 6] {
        [self.x, self.y, self.v, self.beta, self.psi, self.w_z]
    }

    fn from_array([x, y, v, beta, psi, w_z]: [f64; 6]) -> State {
        State {
            x,
            y,
            v,
            beta,
            psi,
            w_z,
        }
    }
}

/// The computed outputs, named as in the model description.
#[derive(Debug, Clone, Copy)]
pub struct Outputs {
    pub a_x: f64,
    pub a_y: f64,
    pub alpha_f: f64,
    pub alpha_r: f64,
    pub F_sf: f64,
    pub F_sr: f64,
    pub F_lf: f64,
    pub F_lr: f64,
    pub w_mot: f64,
    pub M_mot: f64,
    pub delta_w: f64,
}

impl Outputs {
    pub fn named(&self) -> [(&'static str, f64); 11] {
        [
            ("a_x", self.a_x),
            ("a_y", self.a_y),
            ("alpha_f", self.alpha_f),
            ("alpha_r", self.alpha_r),
            ("F_sf", self.F_sf),
            ("F_sr", self.F_sr),
            ("F_lf", self.F_lf),
            ("F_lr", self.F_lr),
            ("w_mot", self.w_mot),
            ("M_mot", self.M_mot),
            ("delta_w", self.delta_w),
        ]
    }
}

/// Rolling resistance coefficient `f_R(v)`, with `V = 3.6 v` in km/h.
pub fn rolling_resistance_coefficient(p: &Params, v: f64) -> f64 {
    let v_kmh_per_100 = 3.6 * v / 100.0;
    p.f_R0 + p.f_R1 * v_kmh_per_100 + p.f_R4 * v_kmh_per_100.powi(4)
}

/// Engine speed used for the torque: `max(v i_g i_t / R, w_idle)`.
pub fn engine_speed(p: &Params, v: f64, gear: i32) -> f64 {
    (v * p.i_g(gear) * p.i_t / p.R).max(p.w_idle)
}

/// `M_mot = f1(phi) f2(w) + (1 - f1(phi)) f3(w)`.
pub fn engine_torque(phi: f64, w: f64) -> f64 {
    let f1 = 1.0 - (-3.0 * phi).exp();
    let f2 = -37.8 + 1.54 * w - 0.0019 * w * w;
    let f3 = -34.9 - 0.04775 * w;
    f1 * f2 + (1.0 - f1) * f3
}

/// The lateral force of one axle at slip angle `alpha`.
fn lateral_force(tyre: TyreModel, alpha: f64, pacejka: [f64; 4], at: [f64; 2]) -> f64 {
    match tyre {
        TyreModel::Pacejka => {
            let [b, c, d, e] = pacejka;
            let ba = b * alpha;
            d * (c * (ba - e * (ba - ba.atan())).atan()).sin()
        }
        TyreModel::AT => {
            let [c1, c2] = at;
            c1 * (c2 * alpha).atan()
        }
    }
}

/// Everything docs/model.md computes from state and inputs, plus the air forces.
struct Forces {
    out: Outputs,
    F_Ax: f64,
    F_Ay: f64,
}

fn forces(p: &Params, s: &State, u: &Inputs, tyre: TyreModel) -> Forces {
    let (v, beta) = (s.v, s.beta);
    let alpha_f = u.delta - ((p.l_f * s.w_z - v * beta.sin()) / (v * beta.cos())).atan();
    let alpha_r = ((p.l_r * s.w_z + v * beta.sin()) / (v * beta.cos())).atan();
    let F_sf = lateral_force(
        tyre,
        alpha_f,
        [p.B_f, p.C_f, p.D_f, p.E_f],
        [p.cAT1_f, p.cAT2_f],
    );
    let F_sr = lateral_force(
        tyre,
        alpha_r,
        [p.B_r, p.C_r, p.D_r, p.E_r],
        [p.cAT1_r, p.cAT2_r],
    );

    let w_mot = engine_speed(p, v, u.gear);
    let M_mot = engine_torque(u.phi, w_mot);
    let M_wheel = p.i_g(u.gear) * p.i_t * M_mot;
    let f_R = rolling_resistance_coefficient(p, v);
    let F_zf = p.m * p.l_r * p.g / (p.l_f + p.l_r);
    let F_zr = p.m * p.l_f * p.g / (p.l_f + p.l_r);
    let F_lf = -2.0 / 3.0 * u.F_B - f_R * F_zf;
    let F_lr = M_wheel / p.R - 1.0 / 3.0 * u.F_B - f_R * F_zr;

    let F_Ax = 0.5 * p.c_w * p.rho * p.A * v * v;
    let F_Ay = 0.5 * p.c_y * p.rho * p.A * u.v_wind * u.v_wind.abs();

    let d = u.delta;
    let a_x = (F_lr - F_Ax + F_lf * d.cos() - F_sf * d.sin()) / p.m;
    let a_y = (F_sr - F_Ay + F_lf * d.sin() + F_sf * d.cos()) / p.m;
    Forces {
        out: Outputs {
            a_x,
            a_y,
            alpha_f,
            alpha_r,
            F_sf,
            F_sr,
            F_lf,
            F_lr,
            w_mot,
            M_mot,
            delta_w: p.i_L * d,
        },
        F_Ax,
        F_Ay,
    }
}

/// The outputs docs/model.md defines for state `s` and inputs `u`.
pub fn outputs(p: &Params, s: &State, u: &Inputs, tyre: TyreModel) -> Outputs {
    forces(p, s, u, tyre).out
}

/// Equations of motion I.
pub fn derivatives(p: &Params, s: &State, u: &Inputs, tyre: TyreModel) -> [f64; 6] {
    let Forces { out, F_Ax, F_Ay } = forces(p, s, u, tyre);
    let (v, beta, d) = (s.v, s.beta, u.delta);
    let long = out.F_lr - F_Ax;
    let lat = out.F_sr - F_Ay;
    let v_dot = (long * beta.cos() + out.F_lf * (d + beta).cos()
        - lat * beta.sin()
        - out.F_sf * (d + beta).sin())
        / p.m;
    let beta_dot = s.w_z
        - (long * beta.sin()
            + out.F_lf * (d + beta).sin()
            + lat * beta.cos()
            + out.F_sf * (d + beta).cos())
            / (p.m * v);
    let w_z_dot = (out.F_sf * p.l_f * d.cos() - out.F_sr * p.l_r - F_Ay * p.e_SP
        + out.F_lf * p.l_f * d.sin())
        / p.I_zz;
    [
        v * (s.psi - beta).cos(),
        v * (s.psi - beta).sin(),
        v_dot,
        beta_dot,
        s.w_z,
        w_z_dot,
    ]
}

/// Integrates equations of motion I over `duration` with the classical
/// fixed-step RK4 and `steps` steps, inputs held constant.
pub fn rk4(
    p: &Params,
    start: State,
    u: &Inputs,
    tyre: TyreModel,
    duration: f64,
    steps: usize,
) -> State {
    let h = duration / steps as f64;
    let f = |y: [f64; 6]| derivatives(p, &State::from_array(y), u, tyre);
    let axpy = |y: [f64; 6], a: f64, k: [f64; 6]| std::array::from_fn(|i| y[i] + a * k[i]);
    let mut y = start.to_array();
    for _ in 0..steps {
        let k1 = f(y);
        let k2 = f(axpy(y, h / 2.0, k1));
        let k3 = f(axpy(y, h / 2.0, k2));
        let k4 = f(axpy(y, h, k3));
        y = std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    State::from_array(y)
}
