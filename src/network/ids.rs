//! Typed ids of a network's parts: members, friction elements and force elements. An id is the
//! part's index in its list of the [`Network`](super::Network) (its position in the state vector
//! for a member), so it costs nothing to use; the type says which list it indexes.

macro_rules! id {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(usize);

        impl $name {
            /// The id of the part at `index` in its list of the network.
            #[inline]
            pub const fn new(index: usize) -> Self {
                $name(index)
            }

            /// The part's index in its list of the network.
            #[inline]
            pub const fn index(self) -> usize {
                self.0
            }
        }
    };
}

id!(
    /// A member (a rotating member or the translating vehicle body) of a network.
    MemberId
);
id!(
    /// A friction element (clutch, brake, one-way clutch) of a network.
    FrictionId
);
id!(
    /// A force element (engine, converter, shaft, tyre, load, a plugin's part) of a network.
    ForceId
);
