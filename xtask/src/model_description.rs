//! The model description, read by the workspace's one reader
//! (`modelDescription/reader`), which the build script and the tests share.

pub use ::model_description::*;
