//! Friction (under construction on the friction branch).
