//! What the SSP generator needs to know of an FMU: read from its modelDescription.xml.

use std::io::Read;
use std::path::Path;

#[derive(Debug, Clone)]
pub struct Port {
    pub name: String,
    /// "input" or "output".
    pub causality: String,
    /// "Real", "Integer", "Boolean" or "String".
    pub ty: String,
}

#[derive(Debug, Clone)]
pub struct FmuInfo {
    pub ports: Vec<Port>,
}

pub fn read(path: &Path) -> Result<FmuInfo, String> {
    let file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipArchive::new(file)
        .map_err(|e| format!("{}: not an FMU archive: {e}", path.display()))?;
    let mut xml = String::new();
    zip.by_name("modelDescription.xml")
        .map_err(|e| format!("{}: no modelDescription.xml: {e}", path.display()))?
        .read_to_string(&mut xml)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    parse(&xml).map_err(|e| format!("{}: {e}", path.display()))
}

pub fn parse(xml: &str) -> Result<FmuInfo, String> {
    let doc = roxmltree::Document::parse(xml).map_err(|e| format!("modelDescription.xml: {e}"))?;
    let root = doc.root_element();
    let mut ports = Vec::new();
    for v in root
        .descendants()
        .filter(|n| n.has_tag_name("ScalarVariable"))
    {
        let causality = v.attribute("causality").unwrap_or("local");
        if causality != "input" && causality != "output" {
            continue;
        }
        let ty = v
            .children()
            .find(|c| c.is_element())
            .map(|c| c.tag_name().name().to_string())
            .ok_or("a ScalarVariable without a type element")?;
        ports.push(Port {
            name: v
                .attribute("name")
                .ok_or("a ScalarVariable without a name")?
                .to_string(),
            causality: causality.to_string(),
            ty,
        });
    }
    Ok(FmuInfo { ports })
}
