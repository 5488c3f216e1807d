//! The sensors and the estimator's settings as the board receives them at its set-up
//! ([`SensingMsg`], in [`super::SettingsMsg`]): single precision, fixed size, the sensors'
//! kind as a `u32`.

use controller::estimate::{EstimatorSettings, MAX_SENSORS, SensorKind, Sensors};

/// [`SensingMsg::kind`]: the board reads the request's state (full sensing).
pub const SENSING_STATE: u32 = 0;
/// [`SensingMsg::kind`]: markers, through the estimator.
pub const SENSING_MARKERS: u32 = 1;
/// [`SensingMsg::kind`]: strain sensors, through the estimator.
pub const SENSING_STRAIN: u32 = 2;

/// Sensors and the estimator's settings, single precision.
pub type SensorsF32 = (Sensors<f32>, EstimatorSettings<f32>);

/// What the board's controller sees of the arm: the request's state, or its reading through
/// the estimator of these sensors and settings (see `controller::estimate`). Units are the
/// estimator's: m, rad, m⁻¹, s.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct SensingMsg {
    /// [`SENSING_STATE`], [`SENSING_MARKERS`] or [`SENSING_STRAIN`].
    pub kind: u32,
    /// How many sensors, at most [`MAX_SENSORS`].
    pub count: u32,
    /// 1 if each sensor's second value is read (a marker's angle, a strain sensor's stretch).
    pub second: u32,
    /// `EstimatorSettings::iterations`.
    pub iterations: u32,
    /// `EstimatorSettings::min_sensors`.
    pub min_sensors: u32,
    /// 1 if the estimator predicts with the model's motion (`EstimatorSettings::motion`).
    pub motion: u32,
    /// `Sensors::places`, m.
    pub places: [f32; MAX_SENSORS],
    /// `Sensors::noise`.
    pub noise: [f32; 2],
    /// `EstimatorSettings::period`, s.
    pub period: f32,
    /// `EstimatorSettings::acceleration`.
    pub acceleration: f32,
    /// `EstimatorSettings::rate_decay`, s⁻¹.
    pub rate_decay: f32,
    /// `EstimatorSettings::prior`.
    pub prior: f32,
    /// `EstimatorSettings::timeout`, s.
    pub timeout: f32,
    /// `EstimatorSettings::max_age`, s.
    pub max_age: f32,
    /// `EstimatorSettings::shape_error`.
    pub shape_error: [f32; 2],
}

impl SensingMsg {
    /// Full sensing: the board reads the request's state.
    pub const STATE: Self = Self {
        kind: SENSING_STATE,
        count: 0,
        second: 0,
        iterations: 0,
        min_sensors: 0,
        motion: 0,
        places: [0.0; MAX_SENSORS],
        noise: [0.0; 2],
        period: 0.0,
        acceleration: 0.0,
        rate_decay: 0.0,
        prior: 0.0,
        timeout: 0.0,
        max_age: 0.0,
        shape_error: [0.0; 2],
    };

    /// `sensors` and `settings` in single precision.
    pub fn of(sensors: &Sensors<f64>, settings: &EstimatorSettings<f64>) -> Self {
        let single = |v: f64| v as f32;
        Self {
            kind: match sensors.kind {
                SensorKind::Marker => SENSING_MARKERS,
                SensorKind::Strain => SENSING_STRAIN,
            },
            count: sensors.count as u32,
            second: u32::from(sensors.second),
            iterations: settings.iterations,
            min_sensors: settings.min_sensors as u32,
            motion: u32::from(settings.motion),
            places: sensors.places.map(single),
            noise: sensors.noise.map(single),
            period: single(settings.period),
            acceleration: single(settings.acceleration),
            rate_decay: single(settings.rate_decay),
            prior: single(settings.prior),
            timeout: single(settings.timeout),
            max_age: single(settings.max_age),
            shape_error: settings.shape_error.map(single),
        }
    }

    /// The sensors and settings, or `None` for full sensing; `Err` with the kind if it names
    /// none. A count beyond [`MAX_SENSORS`] is the estimator's to refuse.
    pub fn sensors(&self) -> Result<Option<SensorsF32>, u32> {
        let kind = match self.kind {
            SENSING_STATE => return Ok(None),
            SENSING_MARKERS => SensorKind::Marker,
            SENSING_STRAIN => SensorKind::Strain,
            other => return Err(other),
        };
        let sensors = Sensors {
            kind,
            count: self.count as usize,
            places: self.places,
            second: self.second != 0,
            noise: self.noise,
        };
        let settings = EstimatorSettings {
            period: self.period,
            iterations: self.iterations,
            acceleration: self.acceleration,
            rate_decay: self.rate_decay,
            prior: self.prior,
            timeout: self.timeout,
            max_age: self.max_age,
            min_sensors: self.min_sensors as usize,
            shape_error: self.shape_error,
            motion: self.motion != 0,
            adaptation: 0.0,
        };
        Ok(Some((sensors, settings)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sensors and settings go to single precision and come back as they went, field by field;
    /// full sensing is none, an unknown kind is refused.
    #[test]
    fn sensors_round_trip_in_single_precision() {
        let mut places = [0.0; MAX_SENSORS];
        for (k, p) in places.iter_mut().enumerate().take(10) {
            *p = 0.02 * (k + 1) as f64;
        }
        let sensors = Sensors {
            kind: SensorKind::Strain,
            count: 10,
            places,
            second: true,
            noise: [0.5, 1e-3],
        };
        let settings = EstimatorSettings::new(1e-3);
        let msg = SensingMsg::of(&sensors, &settings);
        let (s, e) = msg.sensors().unwrap().unwrap();
        assert_eq!((s.kind, s.count, s.second), (SensorKind::Strain, 10, true));
        assert_eq!(s.places, places.map(|p| p as f32));
        assert_eq!(s.noise, [0.5, 1e-3]);
        assert_eq!(e, EstimatorSettings::<f32>::new(1e-3));
        assert_eq!(SensingMsg::STATE.sensors(), Ok(None));
        let odd = SensingMsg { kind: 7, ..msg };
        assert_eq!(odd.sensors(), Err(7));
    }
}
