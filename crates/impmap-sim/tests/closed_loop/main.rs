//! The closed loop's integration tests, one binary. Its global allocator counts the
//! allocations of the measuring thread (`counting`, the core's test allocator, shared with
//! the core's test binary rather than copied), for the allocation-free step.

#[global_allocator]
static GLOBAL: counting::Counting = counting::Counting;

#[path = "../../../impmap/tests/library/common/counting.rs"]
mod counting;

mod chain_loop;
mod planar_loop;
