//! Benchmark code, shared by `guppy bench` and the comparison scripts: the allocation
//! workloads ([`workload`]), the allocator's timing per solve ([`timing`]) and the controller's
//! per tick ([`ticks`]). Not used by the controller itself; the only part of this crate that
//! reads a clock (the monotonic one, to time solves and ticks).

pub mod ticks;
pub mod timing;
pub mod workload;
