//! Complete aircraft: references and checks for a model of a whole aircraft (theory.md §4, §10).
//!
//! [`rigid`] is the classical rigid-aircraft reference of theory.md §10.2: mass properties, strip
//! theory trim and the longitudinal stability derivatives, modes and closed forms.

pub mod rigid;
