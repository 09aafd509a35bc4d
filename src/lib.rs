//! granstokes
