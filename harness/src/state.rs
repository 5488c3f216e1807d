//! The plant's state as the controller measures it: the one conversion from the plant's
//! run-time-sized vectors to the controller's fixed-size layout, at the controller's grid.

use controller::estimate::Reading;
use controller::law::ArmState;
use controller::math::Vector;
use plant::RodState;

/// The plant's state at the controller's grid of `NC` elements, as from `NC` sensors along
/// the arm: a plant of `N` elements (`NC` dividing `N`, `k = N / NC`) is read at its nodes
/// `k, 2k, …, N` (positions, velocities), and each controller element's angle and angular
/// velocity are the mean of its `k` plant elements'. With `NC = N` this is an exact copy.
///
/// # Panics
/// If `NC` does not divide the plant's element count (the scenario checks it first; see
/// [`measure`]), or the plant's vectors differ in length.
pub fn copy_into<const NC: usize>(from: &RodState, to: &mut ArmState<f64, NC>) {
    let k = from.thetas.len() / NC;
    assert!(
        k * NC == from.thetas.len(),
        "{NC} does not divide the plant's elements"
    );
    for i in 0..NC {
        let node = (i + 1) * k - 1;
        to.positions[i] = from.positions[node];
        to.velocities[i] = from.velocities[node];
        let run = i * k..(i + 1) * k;
        to.thetas[i] = mean(&from.thetas[run.clone()]);
        to.omegas[i] = mean(&from.omegas[run]);
    }
}

/// The mean of `v` (for one value, that value exactly).
fn mean(v: &[f64]) -> f64 {
    match v {
        [x] => *x,
        _ => v.iter().sum::<f64>() / v.len() as f64,
    }
}

/// The plant state at the controller's `NC` elements (see [`copy_into`]); `None` if `NC` does
/// not divide the plant's elements or the plant's vectors differ in length.
pub fn measure<const NC: usize>(from: &RodState) -> Option<ArmState<f64, NC>> {
    let n = from.thetas.len();
    let sizes = [
        from.positions.len(),
        from.velocities.len(),
        from.omegas.len(),
    ];
    if sizes != [n; 3] || NC == 0 || n % NC != 0 {
        return None;
    }
    let mut to = ArmState::ZERO;
    copy_into(from, &mut to);
    Some(to)
}

/// `from` rounded to single precision into `to`, as a sensor with `f32` output (or a board's
/// bridge) gives it.
pub fn to_single<const N: usize>(from: &ArmState<f64, N>, to: &mut ArmState<f32, N>) {
    let round = |v: Vector<f64>| v.map(|x| x as f32);
    for (t, f) in to.positions.iter_mut().zip(&from.positions) {
        *t = round(*f);
    }
    for (t, f) in to.velocities.iter_mut().zip(&from.velocities) {
        *t = round(*f);
    }
    for (t, f) in to.thetas.iter_mut().zip(&from.thetas) {
        *t = *f as f32;
    }
    for (t, f) in to.omegas.iter_mut().zip(&from.omegas) {
        *t = *f as f32;
    }
}

/// A reading in single precision, as a board receives it.
pub fn reading_to_single(from: &Reading<f64>, to: &mut Reading<f32>) {
    to.frame = from.frame;
    to.present = from.present;
    to.age = from.age as f32;
    for (t, f) in to.values.iter_mut().zip(&from.values) {
        *t = f.map(|v| v as f32);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use controller::ArmParams;

    /// A plant state of 100 elements whose every entry names its place.
    fn numbered() -> RodState {
        let mut s = RodState::straight(&ArmParams::default(), 100);
        for i in 0..100 {
            let x = i as f64;
            s.positions[i] = [x, -x];
            s.velocities[i] = [2.0 * x, 0.5];
            s.thetas[i] = x * 1e-2;
            s.omegas[i] = -x;
        }
        s
    }

    #[test]
    fn the_plant_s_grid_is_copied_exactly() {
        let s = numbered();
        let m = measure::<100>(&s).unwrap();
        assert_eq!(m.positions.to_vec(), s.positions);
        assert_eq!(m.thetas.to_vec(), s.thetas);
        assert_eq!(m.omegas.to_vec(), s.omegas);
    }

    #[test]
    fn a_coarse_grid_reads_every_kth_node_and_averages_its_elements() {
        let m = measure::<20>(&numbered()).unwrap();
        // k = 5: controller node 1 is plant node 5 (index 4), node 20 the tip (index 99).
        assert_eq!(m.positions[0], [4.0, -4.0]);
        assert_eq!(m.positions[19], [99.0, -99.0]);
        assert_eq!(m.velocities[3], [38.0, 0.5]);
        // Element 3 spans plant elements 15–19: means 0.17 and −17.
        assert!((m.thetas[3] - 0.17).abs() < 1e-15);
        assert_eq!(m.omegas[3], -17.0);
    }

    #[test]
    fn a_grid_that_does_not_divide_the_plant_s_is_refused() {
        assert!(measure::<30>(&numbered()).is_none());
        assert!(measure::<0>(&numbered()).is_none());
    }
}
