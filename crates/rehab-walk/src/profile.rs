//! The `--profile` syntax of `rehab walk`: who drives the swing leg.
//!
//! - `nominal`: passive leg, nominal rate (1) injected;
//! - `square:level=0.6,start=0.3,length=0.5`: the seed's protocol (section
//!   IV-A), the target rate `level` during `[start, start + length)` s of
//!   every single support, 1 elsewhere (fields as in `SquareWave::parse`);
//! - `steps:rates=1.0,0.6,1.0`: a pre-recorded target rate per step (the
//!   last repeats), injected over each whole single support in place of
//!   Eq. (5): a torque patient's wishes without its push;
//! - `torque:rates=0.6,1.3,0.9[,gain=G][,limit=L]`: a patient pushing the
//!   swing leg towards an intended rate per step (the last repeats), with
//!   the gain `G` (N m s/rad, default [`DEFAULT_TORQUE_GAIN`], about the
//!   largest the plant's explicit swing-leg integration takes at 1 kHz),
//!   through Eq. (5); `L` bounds the push (N m on every joint, default
//!   none): a weaker patient.
use rehab_control::step_rates::StepRates;
use rehab_sim::lip::{Patient, SquareWave};

/// Default gain of the torque patient (N m s/rad).
pub const DEFAULT_TORQUE_GAIN: f64 = 1000.0;

/// Parses a `--profile` value.
pub fn parse_profile(spec: &str) -> Result<Patient, String> {
    let spec = spec.trim();
    if spec == "nominal" {
        return Ok(Patient::Nominal);
    }
    let (kind, rest) = spec.split_once(':').ok_or_else(|| {
        format!("profile '{spec}': expected 'nominal', 'square:level=..,start=..,length=..', 'steps:rates=..' or 'torque:rates=..[,gain=..][,limit=..]'")
    })?;
    match kind.trim() {
        "square" => SquareWave::parse(rest)
            .map(Patient::Injected)
            .map_err(|e| format!("profile '{spec}': {e}")),
        "torque" => parse_torque(rest).map_err(|e| format!("profile '{spec}': {e}")),
        "steps" => parse_steps(rest).map_err(|e| format!("profile '{spec}': {e}")),
        other => Err(format!(
            "profile '{spec}': unknown kind '{other}' (nominal, square, steps, torque)"
        )),
    }
}

/// The rates of a profile and its other fields, by key.
type Fields<'a> = (Vec<f64>, Vec<(&'a str, f64)>);

/// `rates=0.6,1.3,0.9,gain=40,limit=50`: values without a key continue
/// `rates`. Returns the rates and the other fields, each one of `keys`
/// (`kind` names the profile in the errors).
fn parse_fields<'a>(rest: &str, kind: &str, keys: &[&'a str]) -> Result<Fields<'a>, String> {
    let mut rates = Vec::new();
    let mut fields = Vec::new();
    let mut in_rates = false;
    for part in rest.split(',').map(str::trim) {
        if part.is_empty() {
            return Err("empty field".to_string());
        }
        let (key, value) = match part.split_once('=') {
            Some((k, v)) => (Some(k.trim()), v.trim()),
            None => (None, part),
        };
        let x: f64 = value
            .parse()
            .map_err(|_| format!("'{value}' is not a number"))?;
        if !(x.is_finite() && x > 0.0) {
            return Err(format!("'{part}': must be finite and > 0"));
        }
        match key {
            Some("rates") => {
                in_rates = true;
                rates.push(x);
            }
            Some(k) => match keys.iter().find(|known| **known == k) {
                Some(known) => {
                    in_rates = false;
                    fields.push((*known, x));
                }
                None => {
                    let all = core::iter::once("rates").chain(keys.iter().copied());
                    return Err(format!(
                        "unknown {kind} field '{k}' ({})",
                        all.collect::<Vec<_>>().join(", ")
                    ));
                }
            },
            None if in_rates => rates.push(x),
            None => return Err(format!("'{part}': a value outside 'rates=...'")),
        }
    }
    if rates.is_empty() {
        return Err(format!("{kind} needs rates=r1,r2,..."));
    }
    Ok((rates, fields))
}

/// `rates=0.6,1.3,0.9,gain=40,limit=50`.
fn parse_torque(rest: &str) -> Result<Patient, String> {
    let (rates, fields) = parse_fields(rest, "torque", &["gain", "limit"])?;
    let mut gain = DEFAULT_TORQUE_GAIN;
    let mut effort_limit_nm = f64::INFINITY;
    for (key, x) in fields {
        match key {
            "gain" => gain = x,
            _ => effort_limit_nm = x,
        }
    }
    Ok(Patient::Torque {
        rates,
        gain,
        effort_limit_nm,
    })
}

/// `rates=1.0,0.6,1.0`, as many and as valid as a [`StepRates`] holds (the
/// walk law's capacity).
fn parse_steps(rest: &str) -> Result<Patient, String> {
    let (rates, _) = parse_fields(rest, "steps", &[])?;
    StepRates::new(&rates).map_err(|e| e.to_string())?;
    Ok(Patient::Steps { rates })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rehab_control::step_rates::MAX_STEP_RATES;

    #[test]
    fn good_profiles() {
        assert_eq!(parse_profile("nominal").unwrap(), Patient::Nominal);
        assert_eq!(
            parse_profile("square:level=0.6,start=0.3,length=0.5").unwrap(),
            Patient::Injected(SquareWave {
                level: 0.6,
                start_s: 0.3,
                length_s: 0.5
            })
        );
        assert_eq!(
            parse_profile("steps:rates=1.0,0.6,0.8").unwrap(),
            Patient::Steps {
                rates: vec![1.0, 0.6, 0.8]
            }
        );
        let torque = [
            (
                "torque:rates=0.6,1.3,0.9",
                vec![0.6, 1.3, 0.9],
                DEFAULT_TORQUE_GAIN,
                f64::INFINITY,
            ),
            (
                "torque:rates=0.6,1.3,gain=12.5",
                vec![0.6, 1.3],
                12.5,
                f64::INFINITY,
            ),
            (
                "torque:rates=1.0,0.6,limit=50,gain=300",
                vec![1.0, 0.6],
                300.0,
                50.0,
            ),
        ];
        for (spec, rates, gain, effort_limit_nm) in torque {
            let want = Patient::Torque {
                rates,
                gain,
                effort_limit_nm,
            };
            assert_eq!(parse_profile(spec).unwrap(), want, "{spec}");
        }
    }

    #[test]
    fn profile_syntax_errors_are_explained() {
        let cases = [
            ("", "expected 'nominal'"),
            ("walk", "expected 'nominal'"),
            ("sine:level=0.5", "unknown kind 'sine'"),
            ("square:level=abc", "not a number"),
            ("square:level=-1", "level must be > 0"),
            ("square:speed=2", "unknown square-wave field"),
            ("square:level", "expected key=value"),
            ("torque:", "empty field"),
            ("torque:gain=3", "torque needs rates"),
            ("torque:rates=0.5,,1", "empty field"),
            ("torque:rates=0.5,x", "not a number"),
            ("torque:rates=0", "must be finite and > 0"),
            ("torque:rates=1,gain=2,3", "outside 'rates"),
            (
                "torque:rates=1,stiff=2",
                "unknown torque field 'stiff' (rates, gain, limit)",
            ),
            ("torque:rates=1,limit=0", "must be finite and > 0"),
            ("torque:rates=1,limit=inf", "must be finite and > 0"),
            ("torque:rates=1,limit=50,2", "outside 'rates"),
            ("steps:", "empty field"),
            ("steps:rates=1,gain=2", "unknown steps field 'gain' (rates)"),
            ("steps:rates=1,0", "must be finite and > 0"),
            ("steps:0.5", "outside 'rates"),
            ("sine:level=0.5", "(nominal, square, steps, torque)"),
        ];
        for (spec, want) in cases {
            let err = parse_profile(spec).unwrap_err();
            assert!(err.contains(want), "{spec:?}: {err}");
        }
        let many = format!("steps:rates={}", vec!["1"; MAX_STEP_RATES + 1].join(","));
        let err = parse_profile(&many).unwrap_err();
        assert!(err.contains(&format!("at most {MAX_STEP_RATES}")), "{err}");
        let most = format!("steps:rates={}", vec!["0.9"; MAX_STEP_RATES].join(","));
        assert!(parse_profile(&most).is_ok());
    }
}
