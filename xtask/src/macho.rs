//! What the macOS binary needs beyond what zig's linker gives it: exactly the
//! FMI functions exported, and, after that edit, its arm64 ad-hoc signature
//! brought up to date; and the reading of both for [`crate::binaries`].
//!
//! zig's Mach-O linker ignores `-exported_symbols_list`, so a dylib it links
//! also exports its own image header and DSO handle and two symbols of Rust's
//! precompiled standard library. [`keep_only_exports`] takes them out of the
//! export trie, the table dyld looks symbols up in (`dlsym`, binding), and
//! makes them private in the symbol table, where `nm` lists them; every
//! address stays as it was. The formats are Apple's: `mach-o/loader.h` (load
//! commands, `nlist_64`, the export trie) and `cs_blobs.h` (code signatures).

use sha2::{Digest, Sha256};

const MH_MAGIC_64: u32 = 0xfeed_facf;
const LC_SYMTAB: u32 = 0x2;
const LC_CODE_SIGNATURE: u32 = 0x1d;
const LC_DYLD_INFO: u32 = 0x22;
const LC_DYLD_INFO_ONLY: u32 = 0x8000_0022;
const LC_DYLD_EXPORTS_TRIE: u32 = 0x8000_0033;
/// `nlist_64.n_type` bits: external, private external, the type mask, and
/// "defined in a section".
const N_EXT: u8 = 0x01;
const N_PEXT: u8 = 0x10;
const N_TYPE: u8 = 0x0e;
const N_SECT: u8 = 0x0e;
/// Export flags of a re-exported symbol and of a stub with a resolver, which
/// carry other fields than an address.
const EXPORT_REEXPORT: u64 = 0x08;
const EXPORT_STUB_AND_RESOLVER: u64 = 0x10;
/// The magic numbers of an embedded signature and of its code directory.
const EMBEDDED_SIGNATURE: u32 = 0xfade_0cc0;
const CODE_DIRECTORY: u32 = 0xfade_0c02;
/// The code directory's flag for an ad-hoc signature (`CS_ADHOC`).
pub const CS_ADHOC: u32 = 0x2;
/// `CS_HASHTYPE_SHA256`.
const SHA256: u8 = 2;

/// A symbol of the export trie: its name, flags and address.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Export {
    pub name: String,
    pub flags: u64,
    pub address: u64,
}

/// Where one slice keeps what is edited and checked here.
struct Layout {
    /// The export trie: offset and size in the file.
    trie: (usize, usize),
    /// The symbol table: offset of the `nlist_64` entries, their number, and
    /// the string table's offset and size.
    symbols: (usize, usize, usize, usize),
    /// The embedded code signature, if any: offset and size.
    signature: Option<(usize, usize)>,
}

fn u32_at(bytes: &[u8], at: usize) -> Result<u32, String> {
    bytes
        .get(at..at + 4)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .ok_or(format!("the Mach-O file ends inside a field at byte {at}"))
}

fn be32_at(bytes: &[u8], at: usize) -> Result<u32, String> {
    bytes
        .get(at..at + 4)
        .map(|b| u32::from_be_bytes([b[0], b[1], b[2], b[3]]))
        .ok_or(format!(
            "the code signature ends inside a field at byte {at}"
        ))
}

fn layout(slice: &[u8]) -> Result<Layout, String> {
    if u32_at(slice, 0)? != MH_MAGIC_64 {
        return Err("not a little-endian 64-bit Mach-O file".into());
    }
    let commands = u32_at(slice, 16)? as usize;
    let mut at = 32;
    let (mut trie, mut symbols, mut signature) = (None, None, None);
    for _ in 0..commands {
        let (command, size) = (u32_at(slice, at)?, u32_at(slice, at + 4)? as usize);
        let field = |index: usize| u32_at(slice, at + 8 + 4 * index).map(|v| v as usize);
        match command {
            LC_DYLD_INFO | LC_DYLD_INFO_ONLY => trie = Some((field(8)?, field(9)?)),
            LC_DYLD_EXPORTS_TRIE => trie = Some((field(0)?, field(1)?)),
            LC_SYMTAB => symbols = Some((field(0)?, field(1)?, field(2)?, field(3)?)),
            LC_CODE_SIGNATURE => signature = Some((field(0)?, field(1)?)),
            _ => {}
        }
        if size < 8 {
            return Err(format!("a load command at byte {at} has the size {size}"));
        }
        at += size;
    }
    let trie = trie.ok_or("the Mach-O file has no export trie")?;
    let symbols = symbols.ok_or("the Mach-O file has no symbol table")?;
    for (offset, size) in [trie, (symbols.0, symbols.1 * 16), (symbols.2, symbols.3)] {
        if offset.checked_add(size).is_none_or(|end| end > slice.len()) {
            return Err(format!(
                "a table at byte {offset} of {size} bytes runs past the file's end"
            ));
        }
    }
    Ok(Layout {
        trie,
        symbols,
        signature,
    })
}

/// The symbols the slice's export trie exports: what dyld finds.
pub fn exports(slice: &[u8]) -> Result<Vec<Export>, String> {
    let (offset, size) = layout(slice)?.trie;
    read_trie(&slice[offset..offset + size])
}

/// Removes every symbol but those `keep` accepts from the export trie of the
/// Mach-O file `slice`, makes them private external symbols in its symbol
/// table, and updates its ad-hoc signature if it has one. Returns the names
/// it removed.
pub fn keep_only_exports(
    slice: &mut [u8],
    keep: impl Fn(&str) -> bool,
) -> Result<Vec<String>, String> {
    let layout = layout(slice)?;
    let (offset, size) = layout.trie;
    let (kept, hidden): (Vec<Export>, Vec<Export>) = read_trie(&slice[offset..offset + size])?
        .into_iter()
        .partition(|export| keep(&export.name));
    if hidden.is_empty() {
        return Ok(Vec::new());
    }
    let trie = write_trie(&kept)?;
    if trie.len() > size {
        return Err(format!(
            "the new export trie takes {} bytes, more than the {size} of the old one",
            trie.len()
        ));
    }
    slice[offset..offset + size].fill(0);
    slice[offset..offset + trie.len()].copy_from_slice(&trie);

    let (symbols, count, strings, strings_size) = layout.symbols;
    let string_table = slice[strings..strings + strings_size].to_vec();
    for index in 0..count {
        let entry = symbols + 16 * index;
        let name_at = u32_at(slice, entry)? as usize;
        let n_type = slice[entry + 4];
        let name = string_table
            .get(name_at..)
            .map(|tail| tail.split(|&byte| byte == 0).next().unwrap_or_default())
            .unwrap_or_default();
        let name = String::from_utf8_lossy(name);
        let exported = n_type & N_EXT != 0 && n_type & N_TYPE == N_SECT;
        if exported && hidden.iter().any(|export| export.name == name) {
            slice[entry + 4] = (n_type & !N_EXT) | N_PEXT;
        }
    }
    if let Some((offset, size)) = layout.signature {
        resign(slice, offset, size)?;
    }
    Ok(hidden.into_iter().map(|export| export.name).collect())
}

/// Reads an unsigned LEB128 number at `*at` and moves past it.
fn uleb(bytes: &[u8], at: &mut usize) -> Result<u64, String> {
    let mut value = 0u64;
    for shift in (0..64).step_by(7) {
        let byte = *bytes
            .get(*at)
            .ok_or("the export trie ends inside a number")?;
        *at += 1;
        value |= u64::from(byte & 0x7f) << shift;
        if byte & 0x80 == 0 {
            return Ok(value);
        }
    }
    Err("the export trie holds a number longer than 64 bits".into())
}

fn write_uleb(out: &mut Vec<u8>, mut value: u64) {
    loop {
        let byte = (value & 0x7f) as u8;
        value >>= 7;
        if value == 0 {
            out.push(byte);
            return;
        }
        out.push(byte | 0x80);
    }
}

fn uleb_size(value: u64) -> usize {
    let mut buffer = Vec::new();
    write_uleb(&mut buffer, value);
    buffer.len()
}

/// Every symbol of an export trie, in the trie's order.
pub fn read_trie(trie: &[u8]) -> Result<Vec<Export>, String> {
    let mut exports = Vec::new();
    // (node offset, name so far); a node is visited once at most, so a trie
    // whose edges loop back is read to its end and no further.
    let mut pending = vec![(0usize, Vec::<u8>::new())];
    let mut visited = std::collections::BTreeSet::new();
    while let Some((node, name)) = pending.pop() {
        if trie.is_empty() {
            break;
        }
        if !visited.insert(node) {
            return Err(format!("the export trie's node at {node} is reached twice"));
        }
        let mut at = node;
        let terminal_size = uleb(trie, &mut at)? as usize;
        let children_at = at + terminal_size;
        if terminal_size > 0 {
            let flags = uleb(trie, &mut at)?;
            if flags & (EXPORT_REEXPORT | EXPORT_STUB_AND_RESOLVER) != 0 {
                return Err(format!(
                    "{} is exported with flags {flags:#x}: re-exports and resolvers are not read here",
                    String::from_utf8_lossy(&name)
                ));
            }
            let address = uleb(trie, &mut at)?;
            exports.push(Export {
                name: String::from_utf8_lossy(&name).into_owned(),
                flags,
                address,
            });
        }
        let mut at = children_at;
        let children = *trie
            .get(at)
            .ok_or("the export trie ends before a child count")?;
        at += 1;
        let mut edges = Vec::new();
        for _ in 0..children {
            let end = trie[at..]
                .iter()
                .position(|&byte| byte == 0)
                .ok_or("an edge of the export trie has no end")?;
            let edge = &trie[at..at + end];
            at += end + 1;
            let child = uleb(trie, &mut at)? as usize;
            if child >= trie.len() {
                return Err(format!(
                    "an edge of the export trie points past its end, at {child}"
                ));
            }
            edges.push((child, [name.as_slice(), edge].concat()));
        }
        // Children in the trie's order: the last pushed is read first.
        pending.extend(edges.into_iter().rev());
    }
    Ok(exports)
}

/// A node of the trie being written: its export, if a name ends here, and
/// its edges, each with the index of the node it leads to.
struct Node {
    terminal: Option<(u64, u64)>,
    edges: Vec<(Vec<u8>, usize)>,
}

/// The export trie of `exports`: a prefix tree whose edges from each node
/// begin with different bytes, laid out in preorder, with each node's offset
/// a ULEB128 number whose size depends on the offsets, so the layout is
/// repeated until it no longer changes (as Apple's ld64 does).
pub fn write_trie(exports: &[Export]) -> Result<Vec<u8>, String> {
    if let Some(export) = exports
        .iter()
        .find(|export| export.flags & (EXPORT_REEXPORT | EXPORT_STUB_AND_RESOLVER) != 0)
    {
        return Err(format!("{} is a re-export or has a resolver", export.name));
    }
    let mut entries: Vec<(&[u8], u64, u64)> = exports
        .iter()
        .map(|export| (export.name.as_bytes(), export.flags, export.address))
        .collect();
    entries.sort();
    let mut nodes = Vec::new();
    add_node(&entries, &mut nodes);

    let mut offsets = vec![0u64; nodes.len()];
    loop {
        let mut offset = 0u64;
        let mut changed = false;
        for (index, node) in nodes.iter().enumerate() {
            if offsets[index] != offset {
                offsets[index] = offset;
                changed = true;
            }
            offset += node_size(node, &offsets) as u64;
        }
        if !changed {
            break;
        }
    }
    let mut trie = Vec::new();
    for node in &nodes {
        match node.terminal {
            Some((flags, address)) => {
                let size = uleb_size(flags) + uleb_size(address);
                write_uleb(&mut trie, size as u64);
                write_uleb(&mut trie, flags);
                write_uleb(&mut trie, address);
            }
            None => trie.push(0),
        }
        trie.push(u8::try_from(node.edges.len()).map_err(|_| "a node has over 255 edges")?);
        for (edge, child) in &node.edges {
            trie.extend_from_slice(edge);
            trie.push(0);
            write_uleb(&mut trie, offsets[*child]);
        }
    }
    Ok(trie)
}

/// Adds the node for the sorted `entries` (names with the node's prefix
/// removed) and those below it, in preorder; returns its index.
fn add_node(entries: &[(&[u8], u64, u64)], nodes: &mut Vec<Node>) -> usize {
    let index = nodes.len();
    let terminal = entries
        .iter()
        .find(|(suffix, ..)| suffix.is_empty())
        .map(|&(_, flags, address)| (flags, address));
    nodes.push(Node {
        terminal,
        edges: Vec::new(),
    });
    let rest: Vec<(&[u8], u64, u64)> = entries
        .iter()
        .copied()
        .filter(|(suffix, ..)| !suffix.is_empty())
        .collect();
    let mut start = 0;
    while start < rest.len() {
        let first = rest[start].0[0];
        let end = start
            + rest[start..]
                .iter()
                .take_while(|(s, ..)| s[0] == first)
                .count();
        let group = &rest[start..end];
        let common = group
            .iter()
            .map(|(suffix, ..)| suffix.len())
            .min()
            .map_or(0, |shortest| {
                (1..=shortest)
                    .take_while(|&length| {
                        group
                            .iter()
                            .all(|(s, ..)| s[..length] == group[0].0[..length])
                    })
                    .last()
                    .unwrap_or(1)
            });
        let below: Vec<(&[u8], u64, u64)> = group
            .iter()
            .map(|&(suffix, flags, address)| (&suffix[common..], flags, address))
            .collect();
        let child = add_node(&below, nodes);
        nodes[index]
            .edges
            .push((group[0].0[..common].to_vec(), child));
        start = end;
    }
    index
}

fn node_size(node: &Node, offsets: &[u64]) -> usize {
    let terminal = match node.terminal {
        Some((flags, address)) => {
            let size = uleb_size(flags) + uleb_size(address);
            uleb_size(size as u64) + size
        }
        None => 1,
    };
    terminal
        + 1
        + node
            .edges
            .iter()
            .map(|(edge, child)| edge.len() + 1 + uleb_size(offsets[*child]))
            .sum::<usize>()
}

/// The fields of a code directory that its page hashes depend on.
pub struct CodeDirectory {
    pub flags: u32,
    pub identity: String,
    /// Where the page hashes begin in the file, and their number.
    pub hashes_at: usize,
    pub code_slots: usize,
    pub code_limit: usize,
    pub page_size: usize,
}

/// The code directory of the embedded signature at `offset..offset + size`
/// of `slice`: it must be ad hoc and hash pages with SHA-256.
pub fn code_directory(slice: &[u8], offset: usize, size: usize) -> Result<CodeDirectory, String> {
    if offset.checked_add(size).is_none_or(|end| end > slice.len()) {
        return Err("has a code signature outside the file".into());
    }
    if be32_at(slice, offset)? != EMBEDDED_SIGNATURE {
        return Err("has a code signature that is not an embedded signature blob".into());
    }
    let count = be32_at(slice, offset + 8)? as usize;
    let mut directory = None;
    for index in 0..count.min(64) {
        let entry = offset + 12 + 8 * index;
        if be32_at(slice, entry)? == 0 {
            directory = Some(offset + be32_at(slice, entry + 4)? as usize);
        }
    }
    let at = directory.ok_or("has a code signature without a code directory")?;
    if be32_at(slice, at)? != CODE_DIRECTORY {
        return Err("has a code directory with the wrong magic number".into());
    }
    let flags = be32_at(slice, at + 12)?;
    let hash_offset = be32_at(slice, at + 16)? as usize;
    let identity_offset = be32_at(slice, at + 20)? as usize;
    let code_slots = be32_at(slice, at + 28)? as usize;
    let code_limit = be32_at(slice, at + 32)? as usize;
    let header = slice
        .get(at + 36..at + 40)
        .ok_or("has a short code directory")?;
    let (hash_size, hash_type, page_shift) = (header[0] as usize, header[1], header[3]);
    if flags & CS_ADHOC == 0 {
        return Err(format!(
            "has a code signature that is not ad hoc (flags {flags:#x})"
        ));
    }
    if hash_type != SHA256 || hash_size != 32 {
        return Err(format!(
            "has code hashes of type {hash_type} and {hash_size} bytes; expected SHA-256"
        ));
    }
    let page_size = 1usize
        .checked_shl(u32::from(page_shift))
        .ok_or("has a code directory with an impossible page size")?;
    let hashes_at = at + hash_offset;
    if code_limit > slice.len()
        || code_slots != code_limit.div_ceil(page_size)
        || hashes_at + 32 * code_slots > slice.len()
    {
        return Err(format!(
            "has {code_slots} page hashes for a code limit of {code_limit} bytes"
        ));
    }
    let identity = slice
        .get(at + identity_offset..)
        .unwrap_or_default()
        .iter()
        .take_while(|&&byte| byte != 0)
        .map(|&byte| char::from(byte))
        .collect();
    Ok(CodeDirectory {
        flags,
        identity,
        hashes_at,
        code_slots,
        code_limit,
        page_size,
    })
}

/// The SHA-256 hash of page `slot` of `slice`, as the code directory holds it.
pub fn page_hash(slice: &[u8], directory: &CodeDirectory, slot: usize) -> [u8; 32] {
    let start = slot * directory.page_size;
    let end = (start + directory.page_size).min(directory.code_limit);
    Sha256::digest(&slice[start..end]).into()
}

/// Recomputes the page hashes of the ad-hoc signature at `offset..offset +
/// size` after the pages changed. An ad-hoc signature is nothing but these
/// hashes (and those of the blobs it names, which did not change): no
/// certificate signs them.
fn resign(slice: &mut [u8], offset: usize, size: usize) -> Result<(), String> {
    let directory = code_directory(slice, offset, size).map_err(|fault| format!("it {fault}"))?;
    if directory.code_limit > offset {
        return Err("the code signature lies inside the code it hashes".into());
    }
    for slot in 0..directory.code_slots {
        let hash = page_hash(slice, &directory, slot);
        let at = directory.hashes_at + 32 * slot;
        slice[at..at + 32].copy_from_slice(&hash);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn export(name: &str, address: u64) -> Export {
        Export {
            name: name.to_string(),
            flags: 0,
            address,
        }
    }

    #[test]
    fn a_written_trie_reads_back_with_every_name_whose_prefix_is_another() {
        // fmi2GetReal is a prefix of fmi2GetRealStatus and of
        // fmi2GetRealOutputDerivatives: a trie with one edge per whole name
        // would lead dyld astray on these.
        let exports: Vec<Export> = [
            "_fmi2GetReal",
            "_fmi2GetRealStatus",
            "_fmi2GetRealOutputDerivatives",
            "_fmi2GetInteger",
            "_fmi2DoStep",
            "_x",
        ]
        .iter()
        .enumerate()
        .map(|(index, name)| export(name, 0x1000 + 300 * index as u64))
        .collect();
        let trie = write_trie(&exports).expect("plain exports");
        let mut read = read_trie(&trie).expect("a valid trie");
        read.sort_by(|a, b| a.name.cmp(&b.name));
        let mut expected = exports.clone();
        expected.sort_by(|a, b| a.name.cmp(&b.name));
        assert_eq!(read, expected);
        // Every name begins with "_": the root has that one edge, and the
        // edges below it ("fmi2", "x") begin with different bytes.
        assert_eq!(
            &trie[..4],
            &[0, 1, b'_', 0],
            "the root: no export, one edge \"_\""
        );
    }

    #[test]
    fn the_trie_of_apples_format_description_reads_as_written() {
        // A trie by hand, after mach-o/loader.h: the root with the edge
        // "_main" to a terminal node at offset 9: flags 0, address 0x1000.
        let trie = [
            0, 1, b'_', b'm', b'a', b'i', b'n', 0, 9, 3, 0, 0x80, 0x20, 0,
        ];
        assert_eq!(read_trie(&trie).expect("valid"), [export("_main", 0x1000)]);
        assert_eq!(write_trie(&[export("_main", 0x1000)]).expect("plain"), trie);
    }

    #[test]
    fn a_trie_that_loops_or_points_outside_is_refused() {
        let looping = [0, 1, b'a', 0, 0];
        assert!(read_trie(&looping).is_err());
        let outside = [0, 1, b'a', 0, 40];
        assert!(read_trie(&outside).is_err());
    }
}
