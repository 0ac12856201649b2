//! Writes every FMU's generated `modelDescription.xml` and `documentation/index.html`.
//!
//! `fmu-md OUTDIR`: writes `OUTDIR/<id>/modelDescription.xml`,
//! `OUTDIR/<id>/documentation/index.html` and the FMI 3.0 description
//! `OUTDIR/fmi3/<id>/modelDescription.xml`, and prints one line
//! `<id> <lib_name> <fmi3_lib_name>` per FMU (read by `fmu-build`).
//! `fmu-md --committed`: rewrites the committed copies in `modelDescription/<id>.xml` and
//! `modelDescription/fmi3/<id>.xml`.

use std::path::PathBuf;
use std::process::ExitCode;

fn write(path: PathBuf, text: &str) -> Result<(), String> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn run() -> Result<(), String> {
    let arg = std::env::args()
        .nth(1)
        .ok_or("usage: fmu-md OUTDIR | fmu-md --committed")?;
    for fmu in jointdf_fmus::all() {
        let id = fmu.model_identifier;
        if arg == "--committed" {
            let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../modelDescription");
            write(root.join(format!("{id}.xml")), &(fmu.model_description)())?;
            let fmi3 = (fmu.fmi3_model_description)();
            write(root.join(format!("fmi3/{id}.xml")), &fmi3)?;
        } else {
            let dir = PathBuf::from(&arg).join(id);
            write(dir.join("modelDescription.xml"), &(fmu.model_description)())?;
            write(dir.join("documentation/index.html"), &(fmu.documentation)())?;
            let dir3 = PathBuf::from(&arg).join("fmi3").join(id);
            write(
                dir3.join("modelDescription.xml"),
                &(fmu.fmi3_model_description)(),
            )?;
        }
        println!("{id} {} {}", fmu.lib_name, fmu.fmi3_lib_name);
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fmu-md: {e}");
            ExitCode::FAILURE
        }
    }
}
