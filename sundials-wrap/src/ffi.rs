//! Raw declarations: everything from `sundials-sys`, plus the bindgen output
//! of `csrc/extra.h` (KLU, CVODE's band preconditioner, the version query and
//! the C kernels, csrc/kernels.h).

#![allow(non_upper_case_globals, non_camel_case_types, non_snake_case, dead_code)]

pub use sundials_sys::*;
include!(concat!(env!("OUT_DIR"), "/extra.rs"));

extern "C" {
    /// C's `free`, for the strings that `CVodeGetReturnFlagName` mallocs.
    pub fn free(p: *mut std::ffi::c_void);
}
