//! Joint-space motion of the simulated arm between filmed configurations:
//! the controller's synchronised joint-interpolated move, from the one
//! motion model the CRS driver owns ([`visroad_crs::motion`]), so the
//! datasets film the arm moving as the controller moves it.

pub use visroad_crs::motion::SyncMove as Move;
