//! criterion benchmarks of the gyrofree workspace; see `benches/`.
