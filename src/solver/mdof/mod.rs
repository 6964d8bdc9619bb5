//! Many degrees of freedom: M ẍ + C ẋ + K x = f(t) (notes 5.2.3, 5.6).

pub mod forced;
pub mod free;
pub mod modal;
pub mod model;
pub mod periodic;
pub mod sparse;
pub mod state;
pub mod sweep;
pub mod transient;

pub use model::Model;
