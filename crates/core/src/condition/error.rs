//! The typed errors of signal conditioning.

/// Why a conditioning step refused its input. Every variant names the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConditionError {
    /// The sample rate is not a finite number above zero.
    #[error("sample rate {rate_hz} Hz is not a positive finite number")]
    InvalidRate {
        /// The rate given, Hz.
        rate_hz: f64,
    },
    /// The low-pass cut-off is not a finite number above zero.
    #[error("low-pass cut-off {cutoff_hz} Hz is not a positive finite number")]
    InvalidCutoff {
        /// The cut-off given, Hz.
        cutoff_hz: f64,
    },
    /// The low-pass cut-off is at or above the Nyquist frequency (half the sample rate).
    #[error(
        "low-pass cut-off {cutoff_hz} Hz is at or above the Nyquist frequency {nyquist_hz} Hz \
         (half the sample rate {rate_hz} Hz); choose a cut-off below {nyquist_hz} Hz"
    )]
    CutoffAboveNyquist {
        /// The cut-off given, Hz.
        cutoff_hz: f64,
        /// Half the sample rate, Hz.
        nyquist_hz: f64,
        /// The sample rate, Hz.
        rate_hz: f64,
    },
    /// The low-pass cut-off is too low a fraction of the sample rate to design the filter
    /// accurately ([`crate::condition::MIN_CUTOFF_RATIO`]).
    #[error(
        "low-pass cut-off {cutoff_hz} Hz is below {min_hz} Hz, the lowest a filter at the sample \
         rate {rate_hz} Hz can be designed for"
    )]
    CutoffTooLow {
        /// The cut-off given, Hz.
        cutoff_hz: f64,
        /// The lowest cut-off accepted at this rate, Hz.
        min_hz: f64,
        /// The sample rate, Hz.
        rate_hz: f64,
    },
    /// The filter order is outside `1..=MAX_ORDER`.
    #[error("Butterworth order {order} is outside 1..={max}")]
    InvalidOrder {
        /// The order given.
        order: usize,
        /// The largest order accepted.
        max: usize,
    },
}
