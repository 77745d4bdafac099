//! Reading a text file a user names (a plant, study, policy or server file, a digs
//! CSV) with a size limit checked while reading, so a huge or endless file
//! (`/dev/zero`) is refused after `limit` bytes instead of filling memory.

use std::io::Read;
use std::path::Path;

use crate::error::ConfigError;

/// The most a configuration file (TOML) may hold [bytes]: 16 MiB, far above any
/// real one (a whole plant preset is about 20 kB).
pub const CONFIG_FILE_LIMIT_BYTES: u64 = 16 << 20;

/// The file's text, or why not: it cannot be read, it holds more than `limit`
/// bytes (without reading past them), or it is not UTF-8.
pub fn read_text_file(path: &Path, limit: u64) -> Result<String, ConfigError> {
    let io = |source| ConfigError::Io { path: path.display().to_string(), source };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(limit + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(ConfigError::TooLarge { path: path.display().to_string(), limit });
    }
    String::from_utf8(bytes).map_err(|e| {
        io(std::io::Error::new(std::io::ErrorKind::InvalidData, format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to())))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_endless_file_is_refused_at_the_limit_and_a_small_one_read() {
        let e = read_text_file(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(matches!(e, ConfigError::TooLarge { limit, .. } if limit == 1 << 20), "{e}");
        assert!(e.to_string().contains("/dev/zero: larger than 1048576 bytes"), "{e}");
        let dir = std::env::temp_dir().join(format!("loader-gym-text-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("small.toml");
        std::fs::write(&f, "a = 1\n").unwrap();
        assert_eq!(read_text_file(&f, 6).unwrap(), "a = 1\n");
        assert!(matches!(read_text_file(&f, 5), Err(ConfigError::TooLarge { .. })));
        std::fs::write(&f, [0xff, 0xfe]).unwrap();
        assert!(read_text_file(&f, 100).unwrap_err().to_string().contains("not UTF-8"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
