//! Lqr as every drop-in law is checked (`conformance::drop_in_tests!`).

conformance::drop_in_tests!(lqr::Lqr);
