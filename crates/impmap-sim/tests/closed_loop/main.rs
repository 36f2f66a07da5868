//! The closed loop's integration tests, one binary. Its global allocator counts the
//! allocations of the measuring thread (`counting`), for the allocation-free step.

#[global_allocator]
static GLOBAL: counting::Counting = counting::Counting;

mod counting;

mod chain_loop;
mod planar_loop;
