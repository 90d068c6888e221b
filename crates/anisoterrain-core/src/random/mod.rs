//! Random numbers: the counter-based generator and what is drawn from it.
//!
//! | module     | one job                                                        |
//! |------------|----------------------------------------------------------------|
//! | [`rng`]    | counter-based random numbers (Philox4x64-10) and normal draws  |
//! | [`philox32`] | stream version 2: Philox4x32-10 in SIMD lanes, a word per node |
//! | [`sample`] | windows of standard normals, several per node                  |
//! | [`power`]  | element-wise powers with the same bits on every machine        |
//! | [`dispatch`] | loops compiled for a CPU feature, chosen at run time          |

pub mod dispatch;
pub mod philox32;
pub mod power;
pub mod rng;
pub mod sample;
