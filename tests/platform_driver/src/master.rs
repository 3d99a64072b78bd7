//! The plain fixed-step master of the car and the driver, written once for
//! the platform driver (which runs the closed loop on every platform, in
//! both FMI versions) and the xtask's demonstration (which prints it).
//!
//! The master is Jacobi's, as libcosim's fixed-step algorithm: at each
//! communication point t every connected output is read, then every
//! connected input set, then every unit steps from t to t + h with those
//! inputs. The connections are the systems' (`target/system`), by value
//! reference; the units are already initialised.

/// One unit of the system, seen through the calls the master makes, by
/// value reference; each fails with the name of the call that did.
pub trait Unit {
    fn get_real(&self, reference: u32) -> Result<f64, String>;
    fn get_integer(&self, reference: u32) -> Result<i32, String>;
    fn set_real(&self, reference: u32, value: f64) -> Result<(), String>;
    fn set_integer(&self, reference: u32, value: i32) -> Result<(), String>;
    /// Steps from `t` to `t + h`.
    fn step(&self, t: f64, h: f64) -> Result<(), String>;
}

/// One connection: the output `output` of the unit at `from` feeds the
/// input `input` of the unit at `to`; `integer` for an Integer (FMI 3.0:
/// Int32) pair, else a Real (Float64) one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Link {
    pub from: usize,
    pub output: u32,
    pub to: usize,
    pub input: u32,
    pub integer: bool,
}

/// A value in transit from an output to an input.
#[derive(Clone, Copy)]
enum Value {
    Real(f64),
    Integer(i32),
}

/// Runs `units`, joined by `links`, from time 0 to `steps` communication
/// steps of `h`; `observe(k, t)` is called at every communication point
/// t = k h, the last (k = `steps`) included, before the outputs move.
pub fn run(
    units: &[&dyn Unit],
    links: &[Link],
    h: f64,
    steps: u64,
    observe: &mut dyn FnMut(u64, f64) -> Result<(), String>,
) -> Result<(), String> {
    let unit = |at: usize| {
        units.get(at).copied().ok_or(format!(
            "a connection names unit {at} of a system of {}",
            units.len()
        ))
    };
    let mut values = Vec::with_capacity(links.len());
    for k in 0..=steps {
        let t = k as f64 * h;
        observe(k, t)?;
        if k == steps {
            break;
        }
        values.clear();
        for link in links {
            let from = unit(link.from)?;
            values.push(if link.integer {
                Value::Integer(from.get_integer(link.output)?)
            } else {
                Value::Real(from.get_real(link.output)?)
            });
        }
        for (link, value) in links.iter().zip(&values) {
            let to = unit(link.to)?;
            match *value {
                Value::Integer(value) => to.set_integer(link.input, value)?,
                Value::Real(value) => to.set_real(link.input, value)?,
            }
        }
        for unit in units {
            unit.step(t, h)?;
        }
    }
    Ok(())
}

/// The number of communication steps of `h` from 0 to `stop`.
pub fn steps_to(stop: f64, h: f64) -> u64 {
    (stop / h).round() as u64
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::RefCell;

    /// y' = input, stepped by explicit Euler; the output is y (Real, vr 0)
    /// and twice y rounded (Integer, vr 1); the input is vr 2 (either type).
    struct Integrator {
        y: RefCell<f64>,
        input: RefCell<f64>,
        log: RefCell<Vec<String>>,
    }

    impl Integrator {
        fn new(y: f64) -> Integrator {
            Integrator {
                y: RefCell::new(y),
                input: RefCell::new(0.0),
                log: RefCell::new(Vec::new()),
            }
        }
    }

    impl Unit for Integrator {
        fn get_real(&self, _: u32) -> Result<f64, String> {
            self.log.borrow_mut().push("get".into());
            Ok(*self.y.borrow())
        }
        fn get_integer(&self, _: u32) -> Result<i32, String> {
            Ok((2.0 * *self.y.borrow()).round() as i32)
        }
        fn set_real(&self, _: u32, value: f64) -> Result<(), String> {
            self.log.borrow_mut().push("set".into());
            *self.input.borrow_mut() = value;
            Ok(())
        }
        fn set_integer(&self, _: u32, value: i32) -> Result<(), String> {
            *self.input.borrow_mut() = f64::from(value);
            Ok(())
        }
        fn step(&self, t: f64, h: f64) -> Result<(), String> {
            self.log.borrow_mut().push(format!("step {t}"));
            let input = *self.input.borrow();
            *self.y.borrow_mut() += h * input;
            Ok(())
        }
    }

    #[test]
    fn each_unit_steps_with_the_other_units_outputs_at_the_start_of_the_step() {
        // a' = b, b' = a from a = 1, b = 0 with the Jacobi scheme:
        // a_{k+1} = a_k + h b_k, b_{k+1} = b_k + h a_k, so a_k + b_k = (1 + h)^k.
        let (a, b) = (Integrator::new(1.0), Integrator::new(0.0));
        let links = [
            Link {
                from: 0,
                output: 0,
                to: 1,
                input: 2,
                integer: false,
            },
            Link {
                from: 1,
                output: 0,
                to: 0,
                input: 2,
                integer: false,
            },
        ];
        let mut seen = Vec::new();
        run(&[&a, &b], &links, 0.5, 3, &mut |k, t| {
            seen.push((k, t, *a.y.borrow() + *b.y.borrow()));
            Ok(())
        })
        .expect("runs");
        assert_eq!(
            seen,
            [
                (0, 0.0, 1.0),
                (1, 0.5, 1.5),
                (2, 1.0, 2.25),
                (3, 1.5, 3.375)
            ]
        );
        // Both outputs read before either input is set, then both step.
        let order: Vec<String> = a.log.borrow().iter().take(3).cloned().collect();
        assert_eq!(order, ["get", "set", "step 0"]);
        assert_eq!(b.log.borrow()[..3], ["get", "set", "step 0"]);
    }

    #[test]
    fn an_integer_connection_moves_an_integer() {
        let (a, b) = (Integrator::new(1.2), Integrator::new(0.0));
        let links = [Link {
            from: 0,
            output: 1,
            to: 1,
            input: 2,
            integer: true,
        }];
        run(&[&a, &b], &links, 1.0, 1, &mut |_, _| Ok(())).expect("runs");
        // b' = round(2 a) = 2 for one step of 1 s.
        assert_eq!(*b.y.borrow(), 2.0);
    }

    #[test]
    fn a_connection_to_a_missing_unit_is_named() {
        let a = Integrator::new(0.0);
        let links = [Link {
            from: 0,
            output: 0,
            to: 1,
            input: 2,
            integer: false,
        }];
        let error = run(&[&a], &links, 1.0, 1, &mut |_, _| Ok(())).expect_err("no unit 1");
        assert!(error.contains("unit 1"), "{error}");
    }

    #[test]
    fn the_steps_to_a_stop_time_are_rounded() {
        assert_eq!(steps_to(9.0, 0.01), 900);
        assert_eq!(steps_to(10.0, 0.01), 1000);
    }
}
