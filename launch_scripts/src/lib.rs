//! launch_scripts
