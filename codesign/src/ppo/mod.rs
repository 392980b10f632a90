//! PPO for one universal policy, readable against CleanRL's `ppo_continuous_action.py`:
//! [`mlp`] (networks and their backward pass), [`agent`] (Gaussian actor, critic, the clipped
//! loss and its gradient), [`adam`], [`normalize`] (observation and reward normalisation),
//! [`tanh`] (the hidden activation) and [`train`] (rollouts, GAE, minibatch epochs,
//! checkpoints); [`pair`] (the second thread of the minibatch epochs) and [`wide`] (element-wise
//! loops at the processor's vector width) are how that runs fast without changing its bits.
//!
//! Matrix work uses nalgebra: the networks are small (tens of thousands of parameters), nalgebra's
//! dense products are single-threaded and so give the same bits whatever the thread count, and
//! the workspace already builds it for the robot kinematics.

pub mod adam;
pub mod agent;
pub mod checkpoint;
pub mod mlp;
pub mod normalize;
pub mod pair;
pub mod tanh;
pub mod train;
pub mod wide;
