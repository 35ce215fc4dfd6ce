//! `--webhook-allow`: the hosts and networks a notification may be posted to. Empty (the
//! default) allows none, so that a public server is no relay for requests into the network
//! it runs in.
//!
//! An entry is a host name (`hooks.example.com`), a domain's subdomains (`*.example.com`),
//! an IP address or a CIDR network (`10.0.0.0/8`, `::1/128`). A URL is allowed when its host
//! is a name matching a name entry, or an IP address inside an address or network entry.
//! Names are not resolved: a name entry trusts that name, wherever it points.

use std::net::IpAddr;

use ipnet::IpNet;
use reqwest::Url;

/// One entry of the list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum AllowEntry {
    /// Exactly this host name (lowercase).
    Host(String),
    /// Every subdomain of this domain (lowercase, without the `*.`), not the domain itself.
    Subdomains(String),
    Network(IpNet),
}

impl std::str::FromStr for AllowEntry {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let text = text.trim();
        if let Ok(network) = text.parse::<IpNet>() {
            return Ok(AllowEntry::Network(network));
        }
        if let Ok(address) = text.parse::<IpAddr>() {
            return Ok(AllowEntry::Network(IpNet::from(address)));
        }
        let (subdomains, name) = match text.strip_prefix("*.") {
            Some(rest) => (true, rest),
            None => (false, text),
        };
        let name = name.to_ascii_lowercase();
        let label_ok = |label: &str| {
            (1..=63).contains(&label.len())
                && label
                    .bytes()
                    .all(|b| b.is_ascii_alphanumeric() || b == b'-')
                && !label.starts_with('-')
                && !label.ends_with('-')
        };
        if name.is_empty() || name.len() > 253 || !name.split('.').all(label_ok) {
            return Err(format!(
                "'{text}' is neither a host name, '*.' and a domain, an IP address nor a CIDR network"
            ));
        }
        Ok(if subdomains {
            AllowEntry::Subdomains(name)
        } else {
            AllowEntry::Host(name)
        })
    }
}

/// The list; see the module documentation.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct WebhookAllow {
    pub entries: Vec<AllowEntry>,
}

impl WebhookAllow {
    /// Whether `url` may be posted to; the reason when not.
    pub fn check(&self, url: &Url) -> Result<(), String> {
        if !matches!(url.scheme(), "http" | "https") {
            return Err(format!(
                "scheme '{}' is not http or https",
                url.scheme().escape_debug()
            ));
        }
        if self.entries.is_empty() {
            return Err("this server posts no notifications (--webhook-allow is empty)".to_owned());
        }
        let allowed = match url.host() {
            Some(url::Host::Domain(name)) => {
                let name = name.to_ascii_lowercase();
                self.entries.iter().any(|entry| match entry {
                    AllowEntry::Host(host) => *host == name,
                    AllowEntry::Subdomains(domain) => name
                        .strip_suffix(domain.as_str())
                        .is_some_and(|head| head.len() > 1 && head.ends_with('.')),
                    AllowEntry::Network(_) => false,
                })
            }
            Some(url::Host::Ipv4(address)) => self.contains(IpAddr::V4(address)),
            Some(url::Host::Ipv6(address)) => self.contains(IpAddr::V6(address)),
            None => return Err("the URL has no host".to_owned()),
        };
        if allowed {
            Ok(())
        } else {
            Err(format!(
                "host '{}' is not allowed by --webhook-allow",
                url.host_str().unwrap_or_default().escape_debug()
            ))
        }
    }

    fn contains(&self, address: IpAddr) -> bool {
        // An IPv4-mapped IPv6 address is the IPv4 address it maps.
        let address = match address {
            IpAddr::V6(v6) => v6.to_ipv4_mapped().map_or(address, IpAddr::V4),
            v4 => v4,
        };
        self.entries.iter().any(|entry| match entry {
            AllowEntry::Network(network) => network.contains(&address),
            _ => false,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn allow(entries: &[&str]) -> WebhookAllow {
        WebhookAllow {
            entries: entries.iter().map(|e| e.parse().unwrap()).collect(),
        }
    }

    fn check(list: &WebhookAllow, url: &str) -> Result<(), String> {
        list.check(&Url::parse(url).unwrap())
    }

    #[test]
    fn names_subdomains_addresses_and_networks_allow_what_they_say() {
        let list = allow(&["hooks.example.com", "*.corp.test", "10.0.0.0/8", "::1"]);
        assert!(check(&list, "https://hooks.example.com/a").is_ok());
        assert!(check(&list, "https://HOOKS.example.com:8443/a").is_ok());
        assert!(check(&list, "https://evil.hooks.example.com/").is_err());
        assert!(check(&list, "https://ci.corp.test/x").is_ok());
        assert!(check(&list, "https://corp.test/x").is_err());
        assert!(check(&list, "https://xcorp.test/x").is_err());
        assert!(check(&list, "http://10.1.2.3:9000/").is_ok());
        assert!(check(&list, "http://11.1.2.3/").is_err());
        assert!(check(&list, "http://[::1]:8080/").is_ok());
        assert!(check(&list, "http://[::ffff:10.0.0.1]/").is_ok());
        // A name is not resolved: an address entry does not allow a name.
        assert!(check(&allow(&["127.0.0.1"]), "http://localhost/").is_err());
    }

    #[test]
    fn an_empty_list_and_other_schemes_allow_nothing() {
        let reason = check(&WebhookAllow::default(), "https://example.com/").unwrap_err();
        assert!(reason.contains("--webhook-allow is empty"), "{reason}");
        let reason = check(&allow(&["example.com"]), "ftp://example.com/").unwrap_err();
        assert!(reason.contains("not http or https"), "{reason}");
    }

    #[test]
    fn malformed_entries_are_refused() {
        for bad in ["", "*.", "exa mple.com", "-a.com", "10.0.0.0/33", "a..b"] {
            assert!(bad.parse::<AllowEntry>().is_err(), "{bad}");
        }
    }
}
