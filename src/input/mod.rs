//! What a user gives: points (CSV, streamed), meshes (OBJ, glTF), G-buffers,
//! command-line values, and the generators that stand in for them (the built-in
//! scene and torus, the many-light city, the extreme-case suite).

pub mod args;
pub mod builtin;
pub mod city;
pub mod gbuffer;
pub mod mesh;
pub mod points;
pub mod suite;
pub mod view;
