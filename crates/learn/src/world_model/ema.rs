//! Exponential moving averages of the two adapters (the authors' rollout copies).
//!
//! In stage 2 the rollouts run through EMA copies of the object adapter and the privilege
//! adapter, not through the networks being trained. After every PPO iteration
//! `ema ← ema + r·(online − ema)` with `r = 0.04` (the authors' rate, a decay of 0.96 per
//! iteration, not per gradient step); at each stage-1 checkpoint the copies are hard-set to the
//! online weights. Only the adapters are averaged, not the actors.

use haic_nn::Mlp;

use crate::LearnError;

fn check(ema: &Mlp, online: &Mlp) -> Result<(), LearnError> {
    if ema.sizes() != online.sizes()
        || ema
            .layers()
            .iter()
            .zip(online.layers())
            .any(|(a, b)| a.activation != b.activation)
    {
        return Err(LearnError::Config(format!(
            "EMA network {:?} differs from the online network {:?}",
            ema.sizes(),
            online.sizes()
        )));
    }
    Ok(())
}

/// One averaging step `ema ← ema + rate·(online − ema)` over every weight and bias.
///
/// # Errors
/// [`LearnError::Config`] if the networks differ in shape or `rate` is outside `[0, 1]`.
pub fn ema_update(ema: &mut Mlp, online: &Mlp, rate: f32) -> Result<(), LearnError> {
    check(ema, online)?;
    if !(0.0..=1.0).contains(&rate) {
        return Err(LearnError::Config(format!(
            "EMA rate {rate} outside [0, 1]"
        )));
    }
    for (e, &o) in ema.params.values.iter_mut().zip(&online.params.values) {
        *e += rate * (o - *e);
    }
    Ok(())
}

/// Sets the EMA copy to the online weights (`rate` = 1).
///
/// # Errors
/// [`LearnError::Config`] if the networks differ in shape.
pub fn hard_copy(ema: &mut Mlp, online: &Mlp) -> Result<(), LearnError> {
    check(ema, online)?;
    ema.params.values.copy_from_slice(&online.params.values);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use haic_nn::{Activation, Params};

    /// A 1→1 linear "network": weight w, bias b.
    fn net(w: f32, b: f32) -> Mlp {
        let mut m = Mlp::zeros(&[1, 1], Activation::Identity, Activation::Identity).unwrap();
        m.params = Params::from_values(vec![w, b]);
        m
    }

    #[test]
    fn ema_step_by_hand() {
        // w: 1 → 2, b: −0.5 → 0.5, rate 0.04.
        let online = net(2.0, 0.5);
        let mut ema = net(1.0, -0.5);
        ema_update(&mut ema, &online, 0.04).unwrap();
        // 1 + 0.04·(2 − 1) = 1.04; −0.5 + 0.04·(0.5 + 0.5) = −0.46.
        assert!((ema.params.values[0] - 1.04).abs() < 1e-7);
        assert!((ema.params.values[1] + 0.46).abs() < 1e-7);
        ema_update(&mut ema, &online, 0.04).unwrap();
        // 1.04 + 0.04·0.96 = 1.0784.
        assert!((ema.params.values[0] - 1.0784).abs() < 1e-6);
        // After k steps toward a fixed target the gap is 0.96ᵏ of the first one.
        for _ in 2..30 {
            ema_update(&mut ema, &online, 0.04).unwrap();
        }
        let want = 2.0 - 0.96f64.powi(30);
        assert!(
            (ema.params.values[0] as f64 - want).abs() < 1e-5,
            "{} vs {want}",
            ema.params.values[0]
        );
        hard_copy(&mut ema, &online).unwrap();
        assert_eq!(ema.params.values, online.params.values);
    }

    #[test]
    fn shapes_and_rates_are_checked() {
        let mut a = net(0.0, 0.0);
        let b = Mlp::zeros(&[2, 1], Activation::Identity, Activation::Identity).unwrap();
        assert!(ema_update(&mut a, &b, 0.04).is_err());
        assert!(hard_copy(&mut a, &b).is_err());
        assert!(ema_update(&mut a, &net(1.0, 1.0), 1.5).is_err());
    }
}
