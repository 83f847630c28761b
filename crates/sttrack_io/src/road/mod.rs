//! Road importers: PI tables (.JD), element lists (.ICD), LandXML, OpenDRIVE and recorded path CSV.
