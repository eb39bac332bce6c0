//! What a script may touch on disk. It reads files in its own folder and in the
//! results folder, and writes only into the results folder. It imports modules from
//! its own folder or from its library folder ([`library`]). Every path is resolved
//! (symbolic links and `..` included) before it is checked, so no spelling of a path
//! leads outside. A module that imports itself, directly or through others, is
//! refused with the chain of imports, and so are chains deeper than
//! [`MAX_IMPORT_DEPTH`].

use std::cell::RefCell;
use std::collections::{BTreeMap, HashMap};
use std::path::{Component, Path, PathBuf};
use std::sync::{Arc, Mutex};

use rhai::{Engine, EvalAltResult, Module, Position, Scope, Shared};

use crate::errors::FileError;

/// How deeply modules may import modules that import modules.
pub const MAX_IMPORT_DEPTH: usize = 16;

/// A path a script may not take, or a folder of the run that is not there.
#[derive(Debug, thiserror::Error)]
pub enum SandboxError {
    #[error(transparent)]
    File(#[from] FileError),
    #[error("{} has no folder", .0.display())]
    NoFolder(PathBuf),
    #[error("cannot read \"{name}\" ({}): {error}", path.display())]
    Unreadable {
        name: String,
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("reading \"{name}\" is refused: it is {}, outside the script's folder {} and the results folder {}", real.display(), script_dir.display(), results.display())]
    ReadOutside {
        name: String,
        real: PathBuf,
        script_dir: PathBuf,
        results: PathBuf,
    },
    #[error("writing \"{name}\" is refused: results are written into the results folder {}, so the name must be a relative path without \"..\", such as \"fig17.csv\"", results.display())]
    WriteName { name: String, results: PathBuf },
    /// A folder inside the results folder that is a link elsewhere.
    #[error("writing \"{name}\" is refused: {} leads outside the results folder", folder.display())]
    WriteOutside { name: String, folder: PathBuf },
    /// `lib` names the library folder, or says there is none.
    #[error("importing \"{path}\" is refused: it is {}, outside the script's folder {} and {lib}", real.display(), script_dir.display())]
    ImportOutside {
        path: String,
        real: PathBuf,
        script_dir: PathBuf,
        lib: String,
    },
    #[error("no module \"{path}\": looked for {file} in {} and {lib}", here.display())]
    NoModule {
        path: String,
        file: String,
        here: PathBuf,
        lib: String,
    },
    /// The chain of imports, from the script.
    #[error("import cycle: {0}")]
    ImportCycle(String),
    #[error("modules import each other more than {MAX_IMPORT_DEPTH} deep: {0}")]
    ImportsTooDeep(String),
}

/// The folders of one script run.
#[derive(Debug, Clone)]
pub struct Sandbox {
    /// The script's folder (canonical).
    pub script_dir: PathBuf,
    /// The script's library folder, if it has one ([`library`]; canonical).
    pub lib_dir: Option<PathBuf>,
    /// The results folder (canonical; it exists).
    pub results: PathBuf,
}

/// The library folder of a script in `script_dir` (canonical): the nearest `lib/`
/// folder at or above it, looking no higher than the root of the repository that
/// holds the script (the nearest folder with a `.git` entry). A script outside any
/// repository has only the `lib/` folder beside it: the search never wanders into
/// folders that are not the script's project, such as `/lib`.
pub fn library(script_dir: &Path) -> Option<PathBuf> {
    let root = script_dir
        .ancestors()
        .find(|a| a.join(".git").exists())
        .unwrap_or(script_dir);
    script_dir
        .ancestors()
        .take_while(|a| a.starts_with(root))
        .map(|a| a.join("lib"))
        .find(|l| l.is_dir())
        .and_then(|l| l.canonicalize().ok())
}

impl Sandbox {
    /// `script` must exist; `results` is created if needed.
    pub fn new(script: &Path, results: &Path) -> Result<Sandbox, SandboxError> {
        let script = script
            .canonicalize()
            .map_err(FileError::io("find the script", script))?;
        let script_dir = script
            .parent()
            .ok_or_else(|| SandboxError::NoFolder(script.clone()))?
            .to_path_buf();
        std::fs::create_dir_all(results)
            .map_err(FileError::io("create the results folder", results))?;
        let results = results
            .canonicalize()
            .map_err(FileError::io("find the results folder", results))?;
        let lib_dir = library(&script_dir);
        Ok(Sandbox {
            script_dir,
            lib_dir,
            results,
        })
    }

    /// A file the script reads: `name` relative to the script's folder, else to the
    /// results folder (or absolute), which must lie in the script's folder or the
    /// results folder.
    pub fn readable(&self, name: &str) -> Result<PathBuf, SandboxError> {
        let mut path = self.script_dir.join(name);
        if !path.exists() && self.results.join(name).exists() {
            path = self.results.join(name);
        }
        let real = path
            .canonicalize()
            .map_err(|error| SandboxError::Unreadable {
                name: name.to_string(),
                path,
                error,
            })?;
        if real.starts_with(&self.script_dir) || real.starts_with(&self.results) {
            Ok(real)
        } else {
            Err(SandboxError::ReadOutside {
                name: name.to_string(),
                real,
                script_dir: self.script_dir.clone(),
                results: self.results.clone(),
            })
        }
    }

    /// A file the script writes: a relative path inside the results folder, without
    /// `..`; its folders are created.
    pub fn writable(&self, name: &str) -> Result<PathBuf, SandboxError> {
        let rel = Path::new(name);
        let plain = rel.components().all(|c| matches!(c, Component::Normal(_)));
        if name.is_empty() || !plain {
            return Err(SandboxError::WriteName {
                name: name.to_string(),
                results: self.results.clone(),
            });
        }
        let path = self.results.join(rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(FileError::io("create the folder", parent))?;
            // A folder inside the results that is a link elsewhere would lead outside.
            let real = parent
                .canonicalize()
                .map_err(FileError::io("find the folder", parent))?;
            if !real.starts_with(&self.results) {
                return Err(SandboxError::WriteOutside {
                    name: name.to_string(),
                    folder: parent.to_path_buf(),
                });
            }
        }
        Ok(path)
    }

    /// Where `import "path"` in the file `from` (or the script) finds its module:
    /// `path` (with `.rhai` added if missing) relative to the importing file's folder,
    /// else relative to the library folder; it must lie in the script's folder or the
    /// library folder.
    pub fn module(&self, from: Option<&str>, path: &str) -> Result<PathBuf, SandboxError> {
        let file = if path.ends_with(".rhai") {
            path.to_string()
        } else {
            format!("{path}.rhai")
        };
        let here = from
            .map(Path::new)
            .and_then(Path::parent)
            .map_or_else(|| self.script_dir.clone(), Path::to_path_buf);
        let candidates =
            std::iter::once(here.join(&file)).chain(self.lib_dir.iter().map(|l| l.join(&file)));
        let mut refused = None;
        for candidate in candidates {
            let Ok(real) = candidate.canonicalize() else {
                continue;
            };
            let inside = real.starts_with(&self.script_dir)
                || self.lib_dir.as_ref().is_some_and(|l| real.starts_with(l));
            if inside {
                return Ok(real);
            }
            refused.get_or_insert(real);
        }
        let lib = self.lib_dir.as_ref().map_or(
            "no library folder (lib/ beside it, or above it in its repository)".to_string(),
            |l| format!("the library folder {}", l.display()),
        );
        Err(match refused {
            Some(real) => SandboxError::ImportOutside {
                path: path.to_string(),
                real,
                script_dir: self.script_dir.clone(),
                lib,
            },
            None => SandboxError::NoModule {
                path: path.to_string(),
                file,
                here,
                lib,
            },
        })
    }
}

/// The modules a script run imported: each compiled and evaluated once per run, and
/// the digest of each one's text, for the script hash. Run state: cleared when a
/// `scenario::Session` runs its script again.
#[derive(Default)]
pub struct Imports {
    cache: Mutex<HashMap<PathBuf, Shared<Module>>>,
    /// Each module file read (its path relative to the script's or the library
    /// folder) with the digest of its text: what the script hash covers.
    loaded: Mutex<BTreeMap<String, String>>,
}

impl Imports {
    /// The module files read so far, with the digests of their texts.
    pub fn loaded(&self) -> BTreeMap<String, String> {
        self.loaded
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// Forgets every module, so that the next import reads its file again.
    pub fn clear(&self) {
        self.cache.lock().unwrap_or_else(|e| e.into_inner()).clear();
        self.loaded
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clear();
    }
}

/// Resolves `import` through [`Sandbox::module`], keeping what it loads in [`Imports`].
pub struct Resolver {
    sandbox: Sandbox,
    /// The script (canonical), the bottom of every chain of imports.
    script: PathBuf,
    imports: Arc<Imports>,
}

thread_local! {
    /// The modules this thread is loading, outermost first (a module is evaluated on
    /// the thread that imports it; sweep points import on their own threads).
    static LOADING: RefCell<Vec<PathBuf>> = const { RefCell::new(Vec::new()) };
}

/// Marks a module as being loaded on this thread until dropped.
struct Loading;

impl Loading {
    /// Refuses `file` if this thread is loading it already (a cycle) or the chain is
    /// at its limit.
    fn enter(script: &Path, file: &Path) -> Result<Loading, SandboxError> {
        LOADING.with(|l| {
            let mut l = l.borrow_mut();
            let chain = || {
                std::iter::once(script)
                    .chain(l.iter().map(PathBuf::as_path))
                    .chain(std::iter::once(file))
                    .map(crate::errors::shown)
                    .collect::<Vec<_>>()
                    .join(" → ")
            };
            if file == script || l.iter().any(|p| p == file) {
                return Err(SandboxError::ImportCycle(chain()));
            }
            if l.len() >= MAX_IMPORT_DEPTH {
                return Err(SandboxError::ImportsTooDeep(chain()));
            }
            l.push(file.to_path_buf());
            Ok(Loading)
        })
    }
}

impl Drop for Loading {
    fn drop(&mut self) {
        LOADING.with(|l| l.borrow_mut().pop());
    }
}

impl Resolver {
    pub fn new(sandbox: Sandbox, script: &Path, imports: Arc<Imports>) -> Resolver {
        Resolver {
            sandbox,
            script: script
                .canonicalize()
                .unwrap_or_else(|_| script.to_path_buf()),
            imports,
        }
    }

    /// The name of a module file in the script hash: the same in every checkout.
    fn hashed_name(&self, file: &Path) -> String {
        if let Ok(rel) = file.strip_prefix(&self.sandbox.script_dir) {
            return rel.display().to_string();
        }
        match self.sandbox.lib_dir.as_ref().map(|l| file.strip_prefix(l)) {
            Some(Ok(rel)) => format!("<lib>/{}", rel.display()),
            _ => file.display().to_string(),
        }
    }
}

impl rhai::ModuleResolver for Resolver {
    fn resolve(
        &self,
        engine: &Engine,
        source: Option<&str>,
        path: &str,
        pos: Position,
    ) -> Result<Shared<Module>, Box<EvalAltResult>> {
        let file = self
            .sandbox
            .module(source, path)
            .map_err(|e| Box::new(EvalAltResult::ErrorRuntime(e.to_string().into(), pos)))?;
        if let Some(m) = self
            .imports
            .cache
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(&file)
        {
            return Ok(m.clone());
        }
        let _loading = Loading::enter(&self.script, &file)
            .map_err(|e| Box::new(EvalAltResult::ErrorRuntime(e.to_string().into(), pos)))?;
        let name = file.display().to_string();
        let in_module =
            |e: Box<EvalAltResult>| Box::new(EvalAltResult::ErrorInModule(name.clone(), e, pos));
        let text = std::fs::read_to_string(&file).map_err(|e| {
            Box::new(EvalAltResult::ErrorRuntime(
                format!("cannot read the module {name}: {e}").into(),
                pos,
            ))
        })?;
        self.imports
            .loaded
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(
                self.hashed_name(&file),
                crate::hash::digest(text.as_bytes()),
            );
        let mut ast = engine
            .compile(text)
            .map_err(|e| in_module(Box::new(e.into())))?;
        ast.set_source(name.as_str());
        let module = Module::eval_ast_as_new(Scope::new(), &ast, engine).map_err(in_module)?;
        let module: Shared<Module> = module.into();
        self.imports
            .cache
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(file, module.clone());
        Ok(module)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_stay_inside() {
        let tmp = tempfile::tempdir().unwrap();
        let root = tmp.path().canonicalize().unwrap();
        let dir = root.join("suite/case");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::create_dir_all(root.join("suite/lib")).unwrap();
        std::fs::write(dir.join("s.rhai"), "").unwrap();
        std::fs::write(dir.join("data.csv"), "time,u\n0,1\n").unwrap();
        std::fs::write(root.join("suite/lib/geo.rhai"), "").unwrap();
        std::fs::write(root.join("secret.txt"), "x").unwrap();
        // The suite is a repository: its lib/ is the library of the scripts below it.
        std::fs::write(root.join("suite/.git"), "").unwrap();
        std::os::unix::fs::symlink(root.join("secret.txt"), dir.join("link.txt")).unwrap();
        let sb = Sandbox::new(&dir.join("s.rhai"), &root.join("out")).unwrap();
        assert_eq!(
            sb.lib_dir.as_deref(),
            Some(root.join("suite/lib").as_path())
        );
        assert_eq!(sb.readable("data.csv").unwrap(), dir.join("data.csv"));
        for bad in ["../../secret.txt", "link.txt"] {
            let e = sb.readable(bad).unwrap_err();
            assert!(matches!(e, SandboxError::ReadOutside { .. }), "{e}");
            let e = e.to_string();
            assert!(e.contains("refused") && e.contains("secret.txt"), "{e}");
        }
        let e = sb.readable("/etc/passwd").unwrap_err();
        assert!(matches!(e, SandboxError::ReadOutside { .. }), "{e}");
        assert_eq!(sb.writable("a/b.csv").unwrap(), root.join("out/a/b.csv"));
        for bad in ["../x.csv", "/tmp/x.csv", ""] {
            let e = sb.writable(bad).unwrap_err();
            assert!(matches!(e, SandboxError::WriteName { .. }), "{bad}: {e}");
            assert!(e.to_string().contains("refused"), "{bad}: {e}");
        }
        // Modules: from the script's folder, else from the library; nothing else.
        assert_eq!(
            sb.module(None, "geo").unwrap(),
            root.join("suite/lib/geo.rhai")
        );
        assert_eq!(
            sb.module(None, "../lib/geo").unwrap(),
            root.join("suite/lib/geo.rhai")
        );
        std::fs::write(root.join("evil.rhai"), "").unwrap();
        let e = sb.module(None, "../../evil").unwrap_err();
        assert!(matches!(e, SandboxError::ImportOutside { .. }), "{e}");
        assert!(e.to_string().contains("refused"), "{e}");
        let e = sb.module(None, "nothing").unwrap_err();
        assert!(matches!(e, SandboxError::NoModule { .. }), "{e}");
        assert!(e.to_string().contains("no module"), "{e}");
    }

    #[test]
    fn the_library_is_looked_for_inside_the_project_only() {
        let tmp = tempfile::tempdir().unwrap();
        let root = tmp.path().canonicalize().unwrap();
        // A lib/ above a script outside any repository is not its library (as /lib is
        // not the library of a script in /tmp/rv).
        std::fs::create_dir_all(root.join("lib")).unwrap();
        std::fs::create_dir_all(root.join("rv")).unwrap();
        assert_eq!(library(&root.join("rv")), None);
        // The lib/ beside it is.
        std::fs::create_dir_all(root.join("rv/lib")).unwrap();
        assert_eq!(library(&root.join("rv")), Some(root.join("rv/lib")));
        // In a repository, the nearest lib/ up to the repository's root, not above.
        let case = root.join("repo/scenarios/case");
        std::fs::create_dir_all(&case).unwrap();
        std::fs::create_dir_all(root.join("repo/.git")).unwrap();
        assert_eq!(library(&case), None, "the lib/ above the repository");
        std::fs::create_dir_all(root.join("repo/scenarios/lib")).unwrap();
        assert_eq!(library(&case), Some(root.join("repo/scenarios/lib")));
    }
}
