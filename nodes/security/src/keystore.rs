//! An SROS2 keystore on disk, made as `ros2 security create_keystore` and
//! `create_enclave` make one: one self-signed CA (EC P-256) that is both the
//! identity CA and the permissions CA, the signed domain governance, and per
//! enclave an identity (key and certificate, `CN=<enclave path>`, signed by
//! the CA) with its permissions document signed as S/MIME by the CA.
//!
//! ```text
//! KEYSTORE/public/ca.cert.pem            identity_ca.cert.pem, permissions_ca.cert.pem -> ca.cert.pem
//! KEYSTORE/private/ca.key.pem            identity_ca.key.pem, permissions_ca.key.pem -> ca.key.pem
//! KEYSTORE/enclaves/governance.xml|p7s
//! KEYSTORE/enclaves/<path>/cert.pem key.pem permissions.xml permissions.p7s
//!                          identity_ca.cert.pem permissions_ca.cert.pem governance.p7s (links)
//! ```
//!
//! Keys are written readable by their owner only (0600). The private key of
//! an enclave is PKCS#8 PEM without a password (rustdds cannot decrypt one).

use crate::documents::{governance_xml, permissions_xml, subject_name, xsd_datetime};
use crate::policy::EnclavePolicy;
use crate::SecurityError;
use openssl::asn1::Asn1Time;
use openssl::bn::{BigNum, MsbOption};
use openssl::ec::{EcGroup, EcKey};
use openssl::hash::MessageDigest;
use openssl::nid::Nid;
use openssl::pkcs7::{Pkcs7, Pkcs7Flags};
use openssl::pkey::{PKey, Private};
use openssl::stack::Stack;
use openssl::x509::extension::{BasicConstraints, KeyUsage, SubjectKeyIdentifier};
use openssl::x509::{X509Builder, X509NameBuilder, X509};
use std::path::{Path, PathBuf};

/// How long certificates and permissions stay valid (SROS2 uses ten years).
pub const VALIDITY_DAYS: u32 = 3650;
/// The CA's common name.
pub const CA_NAME: &str = "oil keystore CA";

/// An open keystore: its folder, the CA's certificate and key.
pub struct Keystore {
    root: PathBuf,
    ca_cert: X509,
    ca_key: PKey<Private>,
}

fn crypto(what: &str) -> impl FnOnce(openssl::error::ErrorStack) -> SecurityError + '_ {
    move |source| SecurityError::Crypto { what: what.to_string(), source }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> SecurityError + '_ {
    move |source| SecurityError::Io { path: path.to_path_buf(), source }
}

fn write(path: &Path, bytes: &[u8], private: bool) -> Result<(), SecurityError> {
    use std::io::Write;
    use std::os::unix::fs::OpenOptionsExt;
    // Written beside and renamed, so that a crash never leaves half a key or a document.
    let tmp = path.with_extension("tmp");
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(if private { 0o600 } else { 0o644 })
        .open(&tmp)
        .map_err(io(&tmp))?;
    f.write_all(bytes).and_then(|_| f.sync_all()).map_err(io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io(path))
}

/// `link` -> `target` (relative), replacing what was there.
fn symlink(target: &Path, link: &Path) -> Result<(), SecurityError> {
    match std::fs::symlink_metadata(link) {
        Ok(_) => std::fs::remove_file(link).map_err(io(link))?,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(io(link)(e)),
    }
    std::os::unix::fs::symlink(target, link).map_err(io(link))
}

fn new_key() -> Result<PKey<Private>, SecurityError> {
    let group = EcGroup::from_curve_name(Nid::X9_62_PRIME256V1).map_err(crypto("the P-256 curve"))?;
    let key = EcKey::generate(&group).map_err(crypto("generating an EC key"))?;
    PKey::from_ec_key(key).map_err(crypto("wrapping the EC key"))
}

/// A certificate for `subject`'s `key`, signed by `issuer` (itself when `None`: the CA).
fn certificate(subject: &str, key: &PKey<Private>, issuer: Option<(&X509, &PKey<Private>)>) -> Result<X509, SecurityError> {
    let c = crypto("building a certificate");
    let mut name = X509NameBuilder::new().map_err(crypto("a certificate name"))?;
    name.append_entry_by_nid(Nid::COMMONNAME, subject).map_err(crypto("a certificate name"))?;
    let name = name.build();
    let mut b = X509Builder::new().map_err(crypto("a certificate"))?;
    let mut serial = BigNum::new().map_err(crypto("a serial number"))?;
    serial.rand(127, MsbOption::MAYBE_ZERO, false).map_err(crypto("a serial number"))?;
    let serial = serial.to_asn1_integer().map_err(crypto("a serial number"))?;
    let not_before = Asn1Time::days_from_now(0).map_err(crypto("a validity"))?;
    let not_after = Asn1Time::days_from_now(VALIDITY_DAYS).map_err(crypto("a validity"))?;
    let (issuer_name, signer) = match issuer {
        Some((cert, key)) => (cert.subject_name(), key),
        None => (name.as_ref(), key),
    };
    let built = (|| {
        b.set_version(2)?;
        b.set_serial_number(&serial)?;
        b.set_subject_name(&name)?;
        b.set_issuer_name(issuer_name)?;
        b.set_pubkey(key)?;
        b.set_not_before(&not_before)?;
        b.set_not_after(&not_after)?;
        if issuer.is_none() {
            b.append_extension(BasicConstraints::new().critical().ca().build()?)?;
            b.append_extension(KeyUsage::new().critical().key_cert_sign().crl_sign().digital_signature().build()?)?;
        } else {
            b.append_extension(BasicConstraints::new().critical().build()?)?;
            b.append_extension(KeyUsage::new().critical().digital_signature().key_agreement().build()?)?;
        }
        let ski = SubjectKeyIdentifier::new().build(&b.x509v3_context(None, None))?;
        b.append_extension(ski)?;
        b.sign(signer, MessageDigest::sha256())
    })();
    built.map_err(c)?;
    Ok(b.build())
}

/// Seconds since 1970 now (0 if the clock is before it).
fn unix_now() -> i64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs() as i64).unwrap_or(0)
}

impl Keystore {
    /// Makes a new keystore in `root` (created; it must be empty or absent).
    pub fn create(root: &Path) -> Result<Keystore, SecurityError> {
        if root.join("public/ca.cert.pem").exists() {
            return Err(SecurityError::Keystore { path: root.to_path_buf(), reason: "is a keystore already".into() });
        }
        if root.exists() && std::fs::read_dir(root).map_err(io(root))?.next().is_some() {
            return Err(SecurityError::Keystore { path: root.to_path_buf(), reason: "is not empty".into() });
        }
        for d in ["public", "private", "enclaves"] {
            let p = root.join(d);
            std::fs::create_dir_all(&p).map_err(io(&p))?;
        }
        let ca_key = new_key()?;
        let ca_cert = certificate(CA_NAME, &ca_key, None)?;
        let key_pem = ca_key.private_key_to_pem_pkcs8().map_err(crypto("writing the CA key"))?;
        write(&root.join("private/ca.key.pem"), &key_pem, true)?;
        write(&root.join("public/ca.cert.pem"), &ca_cert.to_pem().map_err(crypto("writing the CA certificate"))?, false)?;
        for role in ["identity_ca", "permissions_ca"] {
            symlink(Path::new("ca.cert.pem"), &root.join(format!("public/{role}.cert.pem")))?;
            symlink(Path::new("ca.key.pem"), &root.join(format!("private/{role}.key.pem")))?;
        }
        let ks = Keystore { root: root.to_path_buf(), ca_cert, ca_key };
        let governance = governance_xml();
        write(&root.join("enclaves/governance.xml"), governance.as_bytes(), false)?;
        write(&root.join("enclaves/governance.p7s"), &ks.sign(governance.as_bytes())?, false)?;
        Ok(ks)
    }

    /// Opens the keystore in `root`.
    pub fn open(root: &Path) -> Result<Keystore, SecurityError> {
        let not_one = |reason: String| SecurityError::Keystore { path: root.to_path_buf(), reason };
        for f in ["public/ca.cert.pem", "private/ca.key.pem", "enclaves/governance.p7s"] {
            if !root.join(f).is_file() {
                return Err(not_one(format!("has no {f}: not a keystore (make one with `oil security create-keystore`)")));
            }
        }
        let read = |f: &str| std::fs::read(root.join(f)).map_err(io(&root.join(f)));
        let ca_cert = X509::from_pem(&read("public/ca.cert.pem")?).map_err(crypto("reading public/ca.cert.pem"))?;
        let ca_key = PKey::private_key_from_pem(&read("private/ca.key.pem")?).map_err(crypto("reading private/ca.key.pem"))?;
        let matches = ca_cert.public_key().map_err(crypto("the CA's public key"))?.public_eq(&ca_key);
        if !matches {
            return Err(not_one("private/ca.key.pem is not the key of public/ca.cert.pem".into()));
        }
        Ok(Keystore { root: root.to_path_buf(), ca_cert, ca_key })
    }

    /// The keystore's folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The folder of enclave `path` (`/oil/simulator` -> `enclaves/oil/simulator`).
    pub fn enclave_dir(&self, path: &str) -> PathBuf {
        self.root.join("enclaves").join(path.trim_start_matches('/'))
    }

    /// `doc` signed by the CA, as S/MIME (multipart/signed, clear text,
    /// the signer's certificate included), as `openssl smime -sign -text` writes it.
    pub fn sign(&self, doc: &[u8]) -> Result<Vec<u8>, SecurityError> {
        let flags = Pkcs7Flags::DETACHED | Pkcs7Flags::TEXT;
        let none = Stack::new().map_err(crypto("signing"))?;
        let p7 = Pkcs7::sign(&self.ca_cert, &self.ca_key, &none, doc, flags).map_err(crypto("signing a document"))?;
        p7.to_smime(doc, flags).map_err(crypto("writing S/MIME"))
    }

    /// Makes (or makes again) enclave `policy.path`: a new identity and its
    /// permissions from `policy`. Returns its folder.
    pub fn create_enclave(&self, policy: &EnclavePolicy) -> Result<PathBuf, SecurityError> {
        let path = &policy.path;
        if !crate::policy::is_enclave_path(path) {
            return Err(SecurityError::Policy(format!("enclave path `{path}`: an absolute ROS name such as /oil/simulator")));
        }
        let dir = self.enclave_dir(path);
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        let key = new_key()?;
        let subject = subject_name(path);
        let cert = certificate(subject.trim_start_matches("CN="), &key, Some((&self.ca_cert, &self.ca_key)))?;
        write(&dir.join("key.pem"), &key.private_key_to_pem_pkcs8().map_err(crypto("writing the enclave key"))?, true)?;
        write(&dir.join("cert.pem"), &cert.to_pem().map_err(crypto("writing the enclave certificate"))?, false)?;
        let now = unix_now();
        let permissions = permissions_xml(policy, &xsd_datetime(now), &xsd_datetime(now + i64::from(VALIDITY_DAYS) * 86_400));
        write(&dir.join("permissions.xml"), permissions.as_bytes(), false)?;
        write(&dir.join("permissions.p7s"), &self.sign(permissions.as_bytes())?, false)?;
        // Links into public/ and to the governance, relative as SROS2 makes them.
        let depth = path.trim_matches('/').split('/').filter(|c| !c.is_empty()).count();
        let up = |levels: usize| PathBuf::from("../".repeat(levels));
        for role in ["identity_ca", "permissions_ca"] {
            let target = up(depth + 1).join(format!("public/{role}.cert.pem"));
            symlink(&target, &dir.join(format!("{role}.cert.pem")))?;
        }
        if depth > 0 {
            // The root enclave `/` is `enclaves/` itself, where the governance already is.
            symlink(&up(depth).join("governance.p7s"), &dir.join("governance.p7s"))?;
        }
        Ok(dir)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use openssl::x509::store::X509StoreBuilder;

    #[test]
    fn a_keystore_holds_an_sros2_layout_whose_signatures_verify_against_its_ca() {
        let tmp = tempfile::tempdir().unwrap();
        let root = tmp.path().join("keys");
        let ks = Keystore::create(&root).unwrap();
        let dir = ks.create_enclave(&EnclavePolicy::allow_all("/oil/simulator")).unwrap();
        assert_eq!(dir, root.join("enclaves/oil/simulator"));
        for f in ["identity_ca.cert.pem", "cert.pem", "key.pem", "permissions_ca.cert.pem", "governance.p7s", "permissions.p7s"] {
            assert!(dir.join(f).is_file(), "{f} missing or a broken link");
        }
        use std::os::unix::fs::PermissionsExt;
        assert_eq!(std::fs::metadata(dir.join("key.pem")).unwrap().permissions().mode() & 0o777, 0o600);
        assert_eq!(std::fs::metadata(root.join("private/ca.key.pem")).unwrap().permissions().mode() & 0o777, 0o600);

        let ca = X509::from_pem(&std::fs::read(dir.join("identity_ca.cert.pem")).unwrap()).unwrap();
        let cert = X509::from_pem(&std::fs::read(dir.join("cert.pem")).unwrap()).unwrap();
        assert!(cert.verify(&ca.public_key().unwrap()).unwrap(), "the identity is signed by the CA");
        let cn = cert.subject_name().entries_by_nid(Nid::COMMONNAME).next().unwrap().data().to_string().unwrap();
        assert_eq!(cn, "/oil/simulator");
        let key = PKey::private_key_from_pem(&std::fs::read(dir.join("key.pem")).unwrap()).unwrap();
        assert!(cert.public_key().unwrap().public_eq(&key));
        assert!(std::fs::read_to_string(dir.join("key.pem")).unwrap().starts_with("-----BEGIN PRIVATE KEY-----"), "PKCS#8");

        let mut store = X509StoreBuilder::new().unwrap();
        store.add_cert(ca.clone()).unwrap();
        let store = store.build();
        for doc in ["governance.p7s", "permissions.p7s"] {
            let smime = std::fs::read(dir.join(doc)).unwrap();
            let (p7, content) = Pkcs7::from_smime(&smime).unwrap();
            let mut out = Vec::new();
            p7.verify(&Stack::new().unwrap(), &store, content.as_deref(), Some(&mut out), Pkcs7Flags::TEXT).unwrap();
            assert!(String::from_utf8(out).unwrap().contains("<dds"), "{doc} carries its XML");
        }
        // Reopened, it signs with the same CA.
        let again = Keystore::open(&root).unwrap();
        assert_eq!(again.ca_cert.to_der().unwrap(), ca.to_der().unwrap());
    }

    #[test]
    fn a_folder_that_is_not_a_keystore_is_refused_with_the_reason() {
        let tmp = tempfile::tempdir().unwrap();
        let err = Keystore::open(tmp.path()).err().unwrap().to_string();
        assert!(err.contains("not a keystore"), "{err}");
        std::fs::write(tmp.path().join("x"), "x").unwrap();
        let err = Keystore::create(tmp.path()).err().unwrap().to_string();
        assert!(err.contains("is not empty"), "{err}");
        let root = tmp.path().join("k");
        Keystore::create(&root).unwrap();
        let err = Keystore::create(&root).err().unwrap().to_string();
        assert!(err.contains("is a keystore already"), "{err}");
        // A CA key that is not the certificate's.
        std::fs::write(root.join("private/ca.key.pem"), new_key().unwrap().private_key_to_pem_pkcs8().unwrap()).unwrap();
        let err = Keystore::open(&root).err().unwrap().to_string();
        assert!(err.contains("is not the key of"), "{err}");
        let ks = Keystore::open(tmp.path().join("k").as_path());
        assert!(ks.is_err());
    }

    #[test]
    fn an_enclave_path_that_leaves_the_keystore_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let ks = Keystore::create(&tmp.path().join("k")).unwrap();
        for bad in ["oil", "/oil/../../x", "/a//b", "/a/./b"] {
            assert!(ks.create_enclave(&EnclavePolicy::allow_all(bad)).is_err(), "{bad}");
        }
    }
}
