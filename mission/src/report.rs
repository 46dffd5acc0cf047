//! The mission report: a summary for humans, and `report.json` with every figure of the
//! summary plus the per-frame trace.
