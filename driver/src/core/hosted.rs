//! The driver's instance as the C boundary hosts it: the `fmu_boundary`
//! trait `Hosted`, for an instance with the logger of either face, each
//! method the instance's own.

use crate::core::Instance;

fmu_boundary::hosted_by_inherent_methods!(Instance);
