//! What the FMI 2.0 and FMI 3.0 harnesses share: the macro that declares a
//! version's [`Api`](crate::fmi2::Api) from its function signatures, and
//! [`Version`], what the kit needs of a version to open its archive and hold
//! an instance of it ([`crate::Fmu`], [`crate::Instance`]).

use std::ffi::c_void;
use std::path::Path;

use crate::model_description::ModelDescription;

/// Declares `Api`, a struct with every function given, resolved by symbol
/// name from a shared library (`Api::load`) or linked into the program
/// (`Api::linked`, with the kit's `linked` feature), and `FUNCTIONS`, their
/// names.
macro_rules! api {
    ($doc:literal; $($name:ident: fn($($arg:ty),*) $(-> $ret:ty)?;)*) => {
        #[doc = $doc]
        pub struct Api {
            $(pub $name: unsafe extern "C" fn($($arg),*) $(-> $ret)?,)*
            /// The library the functions are in, kept loaded while they are
            /// used; `None` for functions linked into the program.
            _library: Option<libloading::Library>,
        }

        /// The names of the functions of [`Api`], as exported.
        pub const FUNCTIONS: &[&str] = &[$(stringify!($name)),*];

        impl Api {
            /// The functions of the shared library at `path`.
            pub fn load(path: &std::path::Path) -> Result<Api, String> {
                // SAFETY: loading the FMU runs no initialisers beyond Rust's
                // own; each symbol is declared with the signature that the
                // headers of its FMI version give it, which the FMU implements.
                unsafe {
                    let library = libloading::Library::new(path)
                        .map_err(|e| format!("cannot load {}: {e}", path.display()))?;
                    Ok(Api {
                        $($name: *library
                            .get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>(
                                concat!(stringify!($name), "\0").as_bytes(),
                            )
                            .map_err(|e| format!("{} is not exported by {}: {e}", stringify!($name), path.display()))?,)*
                        _library: Some(library),
                    })
                }
            }

            /// The functions linked into this program under their FMI names:
            /// the FMU crate's, in-process, called through the C ABI.
            #[cfg(feature = "linked")]
            pub fn linked() -> Api {
                mod symbols {
                    use super::*;
                    unsafe extern "C" {
                        $(pub fn $name($(_: $arg),*) $(-> $ret)?;)*
                    }
                }
                Api {
                    $($name: symbols::$name,)*
                    _library: None,
                }
            }
        }

        impl std::fmt::Debug for Api {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.debug_struct("Api").field("loaded", &self._library.is_some()).finish_non_exhaustive()
            }
        }
    };
}

pub(crate) use api;

/// Implements [`Version`] for the `Api` of the invoking module: its name,
/// where its binary is, how its model description is read, which of its
/// functions the [`Shared`] fields are, and its serialization functions
/// (whose byte type is the only difference of their C signatures).
macro_rules! version {
    (
        name: $name:literal,
        binary: $binary:literal,
        description: $description:path,
        serialize: $serialize:ident,
        deserialize: $deserialize:ident,
        byte: $byte:ty,
        shared: { $($field:ident: $function:ident,)* }
    ) => {
        impl $crate::c_api::Version for Api {
            const NAME: &'static str = $name;
            const BINARY_IN_ARCHIVE: &'static str = $binary;

            fn load(path: &std::path::Path) -> Result<Api, String> {
                Api::load(path)
            }

            #[cfg(feature = "linked")]
            fn linked() -> Api {
                Api::linked()
            }

            fn shared(&self) -> $crate::c_api::Shared {
                $crate::c_api::Shared { $($field: self.$function,)* }
            }

            fn serialize_into(
                &self,
                c: $crate::c_api::Handle,
                state: *mut std::ffi::c_void,
                bytes: &mut [u8],
            ) -> $crate::c_api::Status {
                // SAFETY: the caller's instance and state, which the FMU
                // checks, and `bytes.len()` writable bytes.
                unsafe { (self.$serialize)(c, state, bytes.as_mut_ptr().cast::<$byte>(), bytes.len()) }
            }

            fn deserialize_into(
                &self,
                c: $crate::c_api::Handle,
                bytes: &[u8],
                state: &mut *mut std::ffi::c_void,
            ) -> $crate::c_api::Status {
                // SAFETY: the caller's instance, `bytes.len()` readable bytes
                // and a writable slot.
                unsafe { (self.$deserialize)(c, bytes.as_ptr().cast::<$byte>(), bytes.len(), state) }
            }

            fn model_description(
                xml: &str,
            ) -> Result<$crate::model_description::ModelDescription, String> {
                $description(xml)
            }
        }
    };
}

pub(crate) use version;

/// An instance handle of either version (`fmi2Component`, `fmi3Instance`).
pub type Handle = *mut c_void;
/// A status of either version: `fmi2Status` and `fmi3Status` are C `int`s
/// whose values agree from OK (0) to Fatal (4).
pub type Status = std::ffi::c_int;

/// The functions whose C signatures are the same in FMI 2.0 and FMI 3.0, by
/// what they do, so that [`crate::Instance`] calls them once for both.
#[derive(Clone, Copy, Debug)]
pub struct Shared {
    pub free_instance: unsafe extern "C" fn(Handle),
    pub exit_initialization_mode: unsafe extern "C" fn(Handle) -> Status,
    pub terminate: unsafe extern "C" fn(Handle) -> Status,
    pub reset: unsafe extern "C" fn(Handle) -> Status,
    pub enter_event_mode: unsafe extern "C" fn(Handle) -> Status,
    pub enter_continuous_time_mode: unsafe extern "C" fn(Handle) -> Status,
    pub set_time: unsafe extern "C" fn(Handle, f64) -> Status,
    pub set_continuous_states: unsafe extern "C" fn(Handle, *const f64, usize) -> Status,
    pub get_continuous_states: RealsGetter,
    pub get_derivatives: RealsGetter,
    pub get_event_indicators: RealsGetter,
    pub get_nominals_of_continuous_states: RealsGetter,
    pub get_state: unsafe extern "C" fn(Handle, *mut *mut c_void) -> Status,
    pub set_state: unsafe extern "C" fn(Handle, *mut c_void) -> Status,
    pub free_state: unsafe extern "C" fn(Handle, *mut *mut c_void) -> Status,
    pub serialized_size: unsafe extern "C" fn(Handle, *mut c_void, *mut usize) -> Status,
}

/// The Model Exchange functions that fill an array of reals of a given length.
pub type RealsGetter = unsafe extern "C" fn(Handle, *mut f64, usize) -> Status;

/// What the kit needs of an FMI version: its `Api`, where its binary is in
/// its archive, and how its model description is read.
pub trait Version: Sized + Send + Sync + std::fmt::Debug + 'static {
    /// "FMI 2.0" or "FMI 3.0", for messages.
    const NAME: &'static str;
    /// This platform's binary inside the version's archive.
    const BINARY_IN_ARCHIVE: &'static str;

    /// The functions of the shared library at `path`.
    fn load(path: &Path) -> Result<Self, String>;

    /// The functions linked into this program.
    #[cfg(feature = "linked")]
    fn linked() -> Self;

    /// The functions both versions declare alike.
    fn shared(&self) -> Shared;

    /// `SerializeFMUstate` of `state` of the instance `c` into `bytes`
    /// (the versions differ only in the C type of a byte).
    fn serialize_into(&self, c: Handle, state: *mut c_void, bytes: &mut [u8]) -> Status;

    /// `DeSerializeFMUstate` of `bytes` into the slot `state` of the instance `c`.
    fn deserialize_into(&self, c: Handle, bytes: &[u8], state: &mut *mut c_void) -> Status;

    /// What the kit reads as the model description of the archive whose
    /// `modelDescription.xml` is `xml`.
    fn model_description(xml: &str) -> Result<ModelDescription, String>;
}
