//! `loss_parts!`: a diffusion loss's tensors and their host values, declared from one list.
//!
//! The parts of TrajDiff's and HandDiff's objectives are listed once. The list gives the
//! tensors the loss returns, the numbers read back from them, the order the training loop
//! backpropagates and logs them in, and the log's column names. Written out by hand, those
//! were six lists per loss, and one reordered without the others would have mislabelled a
//! training log without any error.

/// Declares `$loss` (each part a one-element tensor) and `$values` (each part an `f64`), both
/// with the fields of the list in its order, and between them:
/// - `$loss::values`: all parts in one transfer;
/// - `$loss::into_terms`: the parts as an array, the objective first;
/// - `$values::NAMES`: the field names, the training log's columns;
/// - `$values::to_array` and `From<[f64; N]>`: the values in field order.
macro_rules! loss_parts {
    (
        $(#[$loss_meta:meta])*
        $loss:ident,
        $(#[$values_meta:meta])*
        $values:ident,
        $count:literal parts {
            $( $(#[$part_meta:meta])* $part:ident, )+
        }
    ) => {
        $(#[$loss_meta])*
        #[derive(Debug, Clone)]
        pub struct $loss {
            $( $(#[$part_meta])* pub $part: burn::tensor::Tensor<1>, )+
        }

        $(#[$values_meta])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $values {
            $( $(#[$part_meta])* pub $part: f64, )+
        }

        impl $loss {
            /// Reads all parts in one transfer.
            ///
            /// # Errors
            ///
            /// [`NetError::TensorData`](crate::nets::NetError::TensorData) when the values
            /// cannot be read back.
            pub fn values(&self) -> Result<$values, crate::nets::NetError> {
                let terms = self.clone().into_terms();
                Ok(super::motion_terms::read_values(terms.each_ref())?.into())
            }

            /// The parts in the order of the fields, the objective first.
            pub(crate) fn into_terms(self) -> [burn::tensor::Tensor<1>; $count] {
                [$(self.$part),+]
            }
        }

        impl $values {
            /// The names of the parts in the order of the fields: the training log's columns.
            pub const NAMES: [&'static str; $count] = [$(stringify!($part)),+];

            /// The values in the order of the fields.
            pub fn to_array(self) -> [f64; $count] {
                [$(self.$part),+]
            }
        }

        impl From<[f64; $count]> for $values {
            /// The values in the order of the fields.
            fn from([$($part),+]: [f64; $count]) -> Self {
                Self { $($part),+ }
            }
        }
    };
}

pub(crate) use loss_parts;
