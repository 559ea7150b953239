//! Control allocation: the generic adaptive allocator and its 3-DOF and 14-DOF structures, and a
//! weighted least-squares comparator.

pub mod adaptive;
pub mod fourteen_dof;
pub mod three_dof;
pub mod wls;
