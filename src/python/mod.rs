//! The pyo3 + rust-numpy binding layer. It only converts arrays and maps errors.
