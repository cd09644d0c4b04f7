//! epuck_search
