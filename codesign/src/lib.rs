//! The offline co-designer.
