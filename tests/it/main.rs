//! natmo's integration tests, compiled as one binary: each file is a module (run one with
//! `cargo test --release --test it <module>::`). One binary links natmo, Zenoh and Rerun
//! once instead of once per file, which is most of a fresh build's test time.

mod common;

mod arena;
mod arena_disturbed;
mod arena_ompl;
mod arena_remote;
mod arena_suites;
mod attitude_census;
mod attitude_cli;
mod attitude_control;
mod attitude_input;
mod attitude_integrator;
mod attitude_so3;
mod bench_rrt;
mod bundled_worlds;
mod bus_cluster;
mod bus_commands;
mod bus_keys;
mod bus_python;
mod bus_remote;
mod cli;
mod compound;
mod doc_links;
mod faults;
mod fuzz;
mod layers;
mod limits;
mod load_property;
mod nav_contract;
mod planner_contract;
mod prove;
mod reload;
mod robot_cli;
mod robot_collision;
mod robot_cspace;
mod robot_kinematics;
mod robot_nav;
mod security;
mod self_contained;
mod service_catalog;
mod sim_bundled;
mod soak;
mod star_certificate;
mod viz_python;
mod viz_rerun;
mod world_files;
